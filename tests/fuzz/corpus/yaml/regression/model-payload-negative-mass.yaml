# A valid one-joint calibration whose payload has a negative mass: refused at the mass line.
model:
  robot: one-joint
  joints:
    - name: panda_joint1
      motor_inertia: 0.3
      stiffness: 10000
      damping: 7.7
      friction:
        phi1: 0.54615
        phi2: 5.1181
        phi3: 0.039533
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1
      limits:
        q_min: -2.8973
        q_max: 2.8973
        dq_max: 2.175
        tau_max: 87
      torque_noise: 0.03
  payload:
    mass: -0.5
    com: [0, 0, 0]
