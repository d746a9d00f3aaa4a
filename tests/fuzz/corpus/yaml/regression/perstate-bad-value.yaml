recognizer:
  a: 0.9
  force_free:
    a: [1, 2]
