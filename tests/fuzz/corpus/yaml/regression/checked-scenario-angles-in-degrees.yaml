name: t
initial_q: [0, -45, 0, -135, 0, 90, 45]
timeline:
  - {at: 1, move: {q: [0, 0, 0, -90, 0, 90, 45]}}
