controller: [1, 2]
