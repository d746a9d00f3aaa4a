timeline:
  - [0, mode]
