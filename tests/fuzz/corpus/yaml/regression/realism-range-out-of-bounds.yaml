realism:
  model_error:
    payload_mass: [0, 9]
