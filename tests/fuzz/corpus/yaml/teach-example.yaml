# A simulated teaching session for `dteach teach` (Fig. 10 of Ren et al. in closed loop): the
# robot is locked; a double tap (receptor joint 4) makes it force-free; the human grips the
# flange and guides it down and sideways in two strokes, holds still and lets go; after 1 s
# without teaching force the robot locks and saves the median-filtered segment. The path passes
# where paper-table3.yaml puts the human's arm (a sphere at [0.33, 0.12, 0.45], r = 0.06), so
# replaying this trajectory through that scenario collides as in Table 3.
# The flange starts at [0.307, 0.0, 0.597]; the first stroke ends near the sphere's centre,
# the second where the scripted move of paper-table3.yaml ends ([0.252, 0.172, 0.370]).
name: teach-example
seed: 1
duration_s: 8
initial_q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
timeline:
  - {at: 0.0, mode: position}
  - at: 1.0
    double_tap: {link: panda_link5, point: [0, 0, 0.1], direction: [1, 0, 1], duration_s: 0.04, peak_n: 40, interval_s: 0.2, second_ratio: 1.0}
  - at: 1.5
    teaching:
      link: panda_link7
      point: [0, 0, 0.1]
      grip_s: 0.3
      path: [[0.023, 0.12, -0.147], [-0.055, 0.172, -0.227]]
      segment_s: [2.0, 1.5]
      hold_s: 0.5
      release_s: 0.5
      stiffness: 800
      damping: 40
