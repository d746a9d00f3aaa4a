# A deliberately wrong starting point for `dteach identify` (README example, docs/identification.md):
# calibration/panda.yaml with every friction parameter phi1..phi3 x 2, motor inertia B x 1.3,
# stiffness K x 0.7, damping D x 1.5, and link inertial overrides from Gaz et al. 2019 with each
# mass x fm and each inertia tensor (about the CoM) x fi, fm and fi alternating within +-30 %.
# Not a calibration of any robot.
model:
  robot: panda
  source: "deliberately perturbed from calibration/panda.yaml for the identification example; Gaz et al., IEEE RA-L 4(4) 2019 (friction); manufacturer's table (limits); B, K, D, noise chosen in docs/model.md"
  joints:
    - name: panda_joint1
      motor_inertia: 0.39  # B [kg m^2]
      stiffness: 7000.0  # K [Nm/rad]
      damping: 11.55  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 1
        phi1: 1.0923  # [Nm]
        phi2: 10.2362  # [s/rad]
        phi3: 0.079066  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint2
      motor_inertia: 0.39  # B [kg m^2]
      stiffness: 7000.0  # K [Nm/rad]
      damping: 11.55  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 2
        phi1: 1.74448  # [Nm]
        phi2: 18.1314  # [s/rad]
        phi3: 0.051764  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -1.7628  # [rad]
        q_max: 1.7628  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint3
      motor_inertia: 0.39  # B [kg m^2]
      stiffness: 7000.0  # K [Nm/rad]
      damping: 11.55  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 3
        phi1: 1.28136  # [Nm]
        phi2: 20.272  # [s/rad]
        phi3: -0.09214  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint4
      motor_inertia: 0.39  # B [kg m^2]
      stiffness: 7000.0  # K [Nm/rad]
      damping: 11.55  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 4
        phi1: 2.5588  # [Nm]
        phi2: 11.1806  # [s/rad]
        phi3: 0.072388  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -3.0718  # [rad]
        q_max: -0.0698  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint5
      motor_inertia: 0.052000000000000005  # B [kg m^2]
      stiffness: 2100.0  # K [Nm/rad]
      damping: 2.25  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 5
        phi1: 1.67808  # [Nm]
        phi2: 16.6938  # [s/rad]
        phi3: 0.052452  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint6
      motor_inertia: 0.052000000000000005  # B [kg m^2]
      stiffness: 2100.0  # K [Nm/rad]
      damping: 2.25  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 6
        phi1: 0.60602  # [Nm]
        phi2: 34.266  # [s/rad]
        phi3: -0.042094  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -0.0175  # [rad]
        q_max: 3.7525  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint7
      motor_inertia: 0.052000000000000005  # B [kg m^2]
      stiffness: 2100.0  # K [Nm/rad]
      damping: 2.25  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 7
        phi1: 1.12978  # [Nm]
        phi2: 20.672  # [s/rad]
        phi3: 0.0071052  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
  links:  # Gaz et al. 2019 (../shared/models/panda/inertial-friction-gaz2019.csv), mass x fm, inertia x fi
    - name: panda_link1  # fm 1.3, fi 0.7
      mass: 6.461889200000001
      com: [0.003875, 0.002081, 0.0]
      inertia: {ixx: 0.492359, ixy: -9.73e-05, ixz: 0.0047404, iyy: 0.49462699999999993, iyz: 0.013418299999999998, izz: 0.006381899999999999}
    - name: panda_link2  # fm 0.7, fi 1.3
      mass: 0.4528482
      com: [-0.003141, -0.02872, 0.003495]
      inertia: {ixx: 0.010350600000000001, ixy: -0.005102499999999999, ixz: 0.013330199999999999, iyy: 0.036543, iyz: 0.0009152, izz: 0.033793500000000004}
    - name: panda_link3  # fm 1.2, fi 0.8
      mass: 3.8743247999999997
      com: [0.027518, 0.039252, -0.066502]
      inertia: {ixx: 0.0297936, ixy: -0.0038087999999999998, ixz: -0.0091168, iyy: 0.028924000000000002, iyz: -0.010244000000000001, izz: 0.008664}
    - name: panda_link4  # fm 0.8, fi 1.2
      mass: 2.8703160000000003
      com: [-0.05317, 0.104419, 0.027454]
      inertia: {ixx: 0.0310236, ixy: 0.0093552, ixz: -0.0015984, iyy: 0.023462399999999998, iyz: 0.010369199999999999, izz: 0.0339876}
    - name: panda_link5  # fm 1.25, fi 0.75
      mass: 1.5324325
      com: [-0.011953, 0.041065, -0.038437]
      inertia: {ixx: 0.026661749999999998, ixy: -0.00158775, ixz: -0.00302775, iyy: 0.0221055, iyz: 0.00017175, izz: 0.0064702499999999994}
    - name: panda_link6  # fm 0.75, fi 1.25
      mass: 1.24991625
      com: [0.060149, -0.014117, -0.010517]
      inertia: {ixx: 0.002455, ixy: 0.00013625, ixz: -0.0014475, iyy: 0.0054425, iyz: 0.00042625, izz: 0.00679125}
    - name: panda_link7  # fm 1.3, fi 0.7
      mass: 0.9561786
      com: [0.010517, -0.004252, 0.061597]
      inertia: {ixx: 0.008761199999999999, ixy: -0.00029959999999999996, ixz: -0.0008372, iyy: 0.007018899999999999, iyz: -0.0005187, izz: 0.0033705}
