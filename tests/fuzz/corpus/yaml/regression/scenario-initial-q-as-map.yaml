initial_q: {a: 1}
