# `dteach synth signals --config` file: the default event mix divided by 5 (the lighter 1-hour
# log of docs/report.md, "Size and time").
events:
  double_tap: {per_minute: 0.6}
  single_tap: {per_minute: 0.4}
  pseudo_double_tap: {per_minute: 0.2}
  push: {per_minute: 0.3}
  teaching: {per_minute: 0.3}
