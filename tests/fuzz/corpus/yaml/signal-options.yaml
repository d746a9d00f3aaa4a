# Signal generator options (dteach synth signals --config): nested and dotted keys.
seed: 3
logs: 2
duration_s: 60
rate_hz: 100
jitter: 0.1
events:
  double_tap: {per_minute: 4}
  push: {count: 1}
tap:
  interval: {shape: normal, range: [0.1, 0.3], mean: 0.2, stddev: 0.05}
  resonance_hz: [15, 25]
noise.dq_std: 0.001
