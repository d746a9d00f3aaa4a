payload:
  name: gripper
  mass: -1
  com: [0, 0, 0.05]
