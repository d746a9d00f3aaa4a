model:
  robot: r
  joints: {a: 1}
