# Franka Emika Panda gains of the cascade variable-stiffness controller (controller::Params;
# controller::panda_params() embeds this file at build time). Laws and reasons: docs/controller.md.
#
# Checked (tests/controller/controller_test.cpp, PandaGains.*): the closed loop of the whole arm
# (M(q) and dg/dq of RobotModel::panda(), the joints' B, K, D of calibration/panda.yaml, these
# laws), linearized at rest and sampled exactly with the 1 kHz zero-order hold, is stable at 100
# random poses in position, compliant and force-free mode, and every oscillatory mode decays at
# least by 1.6 % per period (|z| <= 0.984, i.e. >= 16 1/s); the e-stop stops each joint.
#
# kp_position [Nm/rad]: the stiffness of libfranka's joint-impedance example, 600 on the four
#   87 Nm joints falling to 50 on the last wrist joint.
# kp_compliant [Nm/rad]: a tenth of it (the paper's "small, non-zero" gain): 10 Nm on joint 1
#   turns it by 0.17 rad (10 deg), a push a human gives and takes back easily.
# k_torque [-]: 1 on every joint. The torque loop raises the transmission modes' frequency, and
#   the sampled loop's phase lag undamps them: with 2 (and the rest as below) the worst mode is
#   |z| = 0.986, and with kd for zeta = 0.7 81 of 400 pose/mode cases are unstable.
# k_velocity [Nm s/rad] on the motor velocity: 10 on joints 1-4, 1 on 5-7. Collocated with the
#   motor torque, it damps the transmission modes (with 6 the worst is |z| = 0.991). It is the
#   only damping in force-free mode: k_velocity / (1 + k_torque) = 5 and 0.5 Nm s/rad at the
#   link, 2.5 Nm to move a large joint at 0.5 rad/s, the paper's "small damping".
# kd [Nm s/rad]: for a damping ratio zeta = 0.5 in position mode at home q = (0, -pi/4, 0,
#   -3pi/4, 0, pi/2, pi/4), with the inertia a joint sees there, I = M_ii(home) + B_i / (1 +
#   k_torque) (the torque loop divides the motor inertia B by 1 + k_torque), minus the link
#   damping the inner loop already adds:
#     kd = 2 zeta sqrt(kp_position I) - k_velocity / (1 + k_torque), rounded to 0.1.
#     M_ii(home) = 0.4612 1.4450 0.8789 0.7887 0.0279 0.0326 0.0049 kg m^2 (RobotModel::panda())
#     B / 2      = 0.15 on joints 1-4, 0.02 on 5-7 kg m^2
#   Why 0.5 and not 0.7: kd acts on the link velocity across the elastic joint (non-collocated)
#   and undamps a ~60 Hz transmission mode that couples the joints through M(q): zeta = 0.7
#   (kd = 21.8 ... 1.1) leaves it at |z| = 0.9986, barely stable, and unstable in 120 of 400
#   cases with k_velocity = 6. Compliant mode keeps the same kd and is overdamped
#   (zeta = 0.5 sqrt(10) = 1.6): no overshoot when the pushing hand lets go.
# tau_max [Nm]: the manufacturer's joint torque limits (as in calibration/panda.yaml).
# estop_speed [rad/s]: ||dq|| below which the e-stop hands over to compliant mode.
# estop_band [rad/s]: smooth-sign half-width of the e-stop on the motor velocity, from
#   dt tau_max / (band B) < 2 with margin: 1e-3 * 87 / (0.3 * 0.3) = 0.97, 1e-3 * 12 / (0.3 * 0.04) = 1.0.
controller:
  kp_position: [600, 600, 600, 600, 250, 150, 50]
  kp_compliant: [60, 60, 60, 60, 25, 15, 5]
  kd: [14.1, 25.9, 19.8, 18.7, 3, 2.3, 0.6]
  k_torque: [1, 1, 1, 1, 1, 1, 1]
  k_velocity: [10, 10, 10, 10, 1, 1, 1]
  tau_max: [87, 87, 87, 87, 12, 12, 12]
  estop_speed: 0.01
  estop_band: 0.3
