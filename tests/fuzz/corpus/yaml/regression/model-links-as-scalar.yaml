model:
  robot: r
  joints: []
  links: 3
