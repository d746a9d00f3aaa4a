realism:
  noise: {offset: 0.5}
