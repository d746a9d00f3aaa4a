base: &b {a: 0.9}
recognizer:
  <<: *b
