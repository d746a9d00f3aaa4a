recognizer:
  c1: [8, 8]
  force_free:
    a: 0.5
    e_f: 0.2
  locked: {}
