model:
  <<: {robot: x}
