timeline:
  - 5
