recognizer:
  c1: [1, 2, 3]
  force_free:
    c1: [1, 2]
    t1: 0.5
