recognizer:
  a: !!binary aGVsbG8=
