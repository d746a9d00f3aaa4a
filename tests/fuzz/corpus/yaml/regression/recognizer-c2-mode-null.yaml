recognizer:
  c2_mode: ~
