name: t
duration_s: 1.5
timeline:
  - {at: 1.3, double_tap: {link: panda_link5, duration_s: 0.04, interval_s: 0.2}}
