name: t
duration_s: 2
timeline:
  - {at: 0.5, double_tap: {link: panda_link5, duration_s: 0.04, interval_s: 0.2, second_ratio: 0}}
  - {at: 1.2, tap: {link: panda_link5, peak_n: 0}}
