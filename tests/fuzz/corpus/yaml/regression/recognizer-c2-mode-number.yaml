recognizer:
  c2_mode: 1
  a_min: 0.3
