model:
  robot: r
  joints:
    - [1, 2]
