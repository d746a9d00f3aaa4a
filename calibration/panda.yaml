# Franka Emika Panda joint calibration: dteach's default model (with calibration/panda.urdf;
# RobotModel::panda() embeds both files at build time). Reasons for every number: docs/model.md.
#
# Published values:
# - friction phi1 [Nm], phi2 [s/rad], phi3 [rad/s]: the sigmoid model of C. Gaz, M. Cognetti,
#   A. Oliva, P. Robuffo Giordano, A. De Luca, "Dynamic Identification of the Franka Emika Panda
#   Robot With Retrieval of Feasible Parameters Using Penalty-Based Optimization", IEEE RA-L 4(4),
#   2019, Table IX of the supplementary material (../shared/models/panda/inertial-friction-gaz2019.csv):
#     tau_f = phi1 / (1 + exp(-phi2 (dq + phi3))) - phi1 / (1 + exp(-phi2 phi3))
#   It replaces the Coulomb/viscous model, so coulomb = viscous = offset = 0.
# - friction link_share 1: Gaz et al. fitted this friction to the measured joint torques tau_J,
#   so it acts on the link side of the torque sensor (docs/model.md, "Friction").
# - limits q_min, q_max [rad], dq_max [rad/s], tau_max [Nm]: the manufacturer's table
#   (../shared/models/panda/README.md).
#
# Not published; plausible values chosen for this class of arm (docs/model.md, "Flexible joints"):
# - motor_inertia B [kg m^2], rotor inertia reflected through the gear: 0.3 on joints 1-4 (middle
#   of the typical 0.1-0.5 for the large joints; all four use the same 87 Nm actuator, so the same
#   value), 0.04 on joints 5-7 (the 12 Nm actuators: B scaled by the torque ratio 12/87 ~ 0.14).
# - stiffness K [Nm/rad] of the harmonic drive + torque sensor: 1e4 on joints 1-4, 3e3 on 5-7.
# - damping D [Nm s/rad]: chosen for a transmission damping ratio zeta = D / (2 sqrt(K B)) of
#   about 0.07 (motor against a locked link), inside the 0.05-0.1 typical of harmonic drives:
#   joints 1-4: D = 7.7 -> zeta = 7.7 / (2 sqrt(1e4 * 0.3)) = 0.070, f = sqrt(K/B)/(2 pi) = 29 Hz;
#   joints 5-7: D = 1.5 -> zeta = 1.5 / (2 sqrt(3e3 * 0.04)) = 0.068, f = 44 Hz.
# - torque_noise [Nm], standard deviation of the joint torque sensor: 0.03 on every joint ("a few
#   hundredths of a Nm"; no per-joint figure is published, so one value for all).
model:
  robot: panda
  source: "Gaz et al., IEEE RA-L 4(4) 2019 (friction); manufacturer's table (limits); B, K, D, noise chosen in docs/model.md"
  joints:
    - name: panda_joint1
      motor_inertia: 0.3  # B [kg m^2]
      stiffness: 10000  # K [Nm/rad]
      damping: 7.7  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 1
        phi1: 0.54615  # [Nm]
        phi2: 5.1181  # [s/rad]
        phi3: 0.039533  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint2
      motor_inertia: 0.3  # B [kg m^2]
      stiffness: 10000  # K [Nm/rad]
      damping: 7.7  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 2
        phi1: 0.87224  # [Nm]
        phi2: 9.0657  # [s/rad]
        phi3: 0.025882  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -1.7628  # [rad]
        q_max: 1.7628  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint3
      motor_inertia: 0.3  # B [kg m^2]
      stiffness: 10000  # K [Nm/rad]
      damping: 7.7  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 3
        phi1: 0.64068  # [Nm]
        phi2: 10.136  # [s/rad]
        phi3: -0.04607  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint4
      motor_inertia: 0.3  # B [kg m^2]
      stiffness: 10000  # K [Nm/rad]
      damping: 7.7  # D [Nm s/rad], zeta = 0.070
      friction:  # Gaz et al. 2019, joint 4
        phi1: 1.2794  # [Nm]
        phi2: 5.5903  # [s/rad]
        phi3: 0.036194  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -3.0718  # [rad]
        q_max: -0.0698  # [rad]
        dq_max: 2.175  # [rad/s]
        tau_max: 87  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint5
      motor_inertia: 0.04  # B [kg m^2]
      stiffness: 3000  # K [Nm/rad]
      damping: 1.5  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 5
        phi1: 0.83904  # [Nm]
        phi2: 8.3469  # [s/rad]
        phi3: 0.026226  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint6
      motor_inertia: 0.04  # B [kg m^2]
      stiffness: 3000  # K [Nm/rad]
      damping: 1.5  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 6
        phi1: 0.30301  # [Nm]
        phi2: 17.133  # [s/rad]
        phi3: -0.021047  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -0.0175  # [rad]
        q_max: 3.7525  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
    - name: panda_joint7
      motor_inertia: 0.04  # B [kg m^2]
      stiffness: 3000  # K [Nm/rad]
      damping: 1.5  # D [Nm s/rad], zeta = 0.068
      friction:  # Gaz et al. 2019, joint 7
        phi1: 0.56489  # [Nm]
        phi2: 10.336  # [s/rad]
        phi3: 0.0035526  # [rad/s]
        coulomb: 0
        viscous: 0
        offset: 0
        link_share: 1  # [-] all on the link side of the torque sensor (docs/model.md, "Friction")
      limits:
        q_min: -2.8973  # [rad]
        q_max: 2.8973  # [rad]
        dq_max: 2.61  # [rad/s]
        tau_max: 12  # [Nm]
      torque_noise: 0.03  # [Nm]
