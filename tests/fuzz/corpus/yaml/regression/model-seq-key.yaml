model:
  [robot]: panda
