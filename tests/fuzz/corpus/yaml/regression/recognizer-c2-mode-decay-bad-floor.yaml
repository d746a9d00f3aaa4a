recognizer:
  c2_mode: decay
  a: 0.5
  a_min: 0.9
  tau_r: -0.1
