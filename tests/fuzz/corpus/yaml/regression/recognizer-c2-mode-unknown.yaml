recognizer:
  c2_mode: exponential
