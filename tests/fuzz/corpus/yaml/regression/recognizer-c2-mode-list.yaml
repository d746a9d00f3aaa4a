recognizer:
  c2_mode: [decay]
