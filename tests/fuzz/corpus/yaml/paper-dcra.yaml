# Table 2 of Ren, Dong, Wu, Chen, "Design of Direct Teaching Behavior of Collaborative Robot Based
# on Force Interaction": the thresholds the authors chose for their 7-dof DCRA robot at 100 Hz.
# `dip` is not in the paper: it is dteach's definition of "two peaks" (docs/recognizer.md, R5).
recognizer:
  c1: [8, 8, 4, 4, 2, 2, 1]  # first-peak threshold per joint [Nm]
  a: 0.99  # second-peak scale, c2 = a * p1 [-]
  t1: 0.1  # earliest tap interval [s]
  t2: 0.3  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.5  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.5  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
