x: &m {k: 1}
recognizer:
  a: *m
