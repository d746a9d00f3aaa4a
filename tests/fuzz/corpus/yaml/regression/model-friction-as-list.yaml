model:
  robot: r
  joints:
    - {name: j, friction: [1]}
