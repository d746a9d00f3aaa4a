realism:
  name: {a: 1}
