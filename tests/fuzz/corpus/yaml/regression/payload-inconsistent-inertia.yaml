# principal moments (0.01, 0.01, 0.1): 0.1 > 0.01 + 0.01, not a rigid body
payload:
  mass: 1
  com: [0, 0, 0]
  inertia: {ixx: 0.1, ixy: 0, ixz: 0, iyy: 0.01, iyz: 0, izz: 0.01}
