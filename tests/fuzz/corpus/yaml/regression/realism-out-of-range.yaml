realism:
  name: heavy
  model_error:
    link_mass: 0.7
