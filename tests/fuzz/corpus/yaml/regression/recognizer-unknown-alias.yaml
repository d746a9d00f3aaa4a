recognizer:
  a: *nowhere
