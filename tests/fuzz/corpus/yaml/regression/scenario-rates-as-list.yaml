rates: [1, 2]
