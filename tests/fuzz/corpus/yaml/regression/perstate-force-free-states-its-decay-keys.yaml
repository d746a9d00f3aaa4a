recognizer:
  c1: [3, 2]
  c2_mode: decay
  a_min: 0.33
  force_free:
    a: 0.26
    c2_mode: constant
    a_min: 0.3
    tau_r: 0.078
