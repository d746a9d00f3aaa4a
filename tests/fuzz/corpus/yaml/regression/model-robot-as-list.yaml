model:
  robot: [a]
