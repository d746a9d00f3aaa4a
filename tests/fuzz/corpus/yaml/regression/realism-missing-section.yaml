model:
  robot: panda
