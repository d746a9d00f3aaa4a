# Section III.C of Ren et al. (Figs. 6-9), physically simulated on the Franka Emika Panda.
name: paper-section3c
seed: 1
duration_s: 34
initial_q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
rates: {physics_hz: 1000, control_hz: 1000, log_hz: 100}
timeline:
  - {at: 0.0, mfric 12.8, mode: position}
  # 4. Locked: a single tap; the body rings.
  - at: 15.0
    tap: {link: panda_link5, point: [0, 0, 0.1], direction: [0, 1, 0], duration_s: 0.02, peak_n: 40}
  # 5. Double tap (joint 4) -> force-free.
  - at: 18.0
    double_tap: {link: panda_link5, point: [0, 0, 0.1], direction: [1, 0, 1], duration_s: 0.04, peak_n: 40, interval_s: 0.2, second_ratio: 1.0}
  - {at: 18.8, mode: force_free}
  - at: 19.5
    teaching:
      link: panda_link7
      point: [0, 0, 0.1]
      grip_s: 0.4
      path: [[0.10, 0.0, 0.0], [0.10, -0.10, 0.05]]
      segment_s: [2.0, 2.0]
      hold_s: 1.0
      release_s: 0.6
      stiffness: 800
      damping: 40
  # 6. Double tap (joint 3) -> locked; double tap (joint 1) -> force-free; the end.
  - at: 27.0
    double_tap: {link: panda_link5, point: [0, 0, 0.0], direction: [0, 1, 0], duration_s: 0.04, peak_n: 35, interval_s: 0.2, second_ratio: 1.0}
  - {at: 27.8, mode: position}
  - at: 30.0
    double_tap: {link: panda_link3, point: [0, 0, 0.1], direction: [0, 1, 0], duration_s: 0.05, peak_n: 70, interval_s: 0.2, second_ratio: 1.0}
  - {at: 30.8, mode: force_free}
