noise: 3
