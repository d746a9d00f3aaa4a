payload:
  mass: 1
  com: [0, 0]
