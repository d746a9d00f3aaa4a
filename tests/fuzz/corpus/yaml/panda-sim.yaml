# Calibration the physical simulator (libs/sim, docs/simulator.md) runs the Panda with.
#
# controller: the gains of calibration/panda-controller.yaml except kd, which is 0.7 times its
#   value there. Why: the linearized closed loop of the full 7-joint arm (M(q) of
#   RobotModel::panda(), the gravity stiffness dg/dq, the joints' B, K, D, the controller laws of
#   docs/controller.md), discretized exactly with the 1 kHz zero-order hold, has a spectral radius
#   above 1 at 64 of 200 random poses with the shipped kd (worst 1.0063, a 55 Hz transmission mode
#   that is stable in continuous time: the link-side derivative term acts across the elastic
#   joint, non-collocated, and the sampling's phase lag undamps it). With kd x 0.7 all 200 poses
#   are stable (worst 1.0 - 2.0e-3), in position and in compliant mode. A single-joint check cannot
#   see this: the unstable mode couples joints through M(q). tests/sim/closed_loop_test.cpp
#   (ControllerGainsAreStableAtRandomPoses) repeats the check on this file.
controller:
  kp_position: [600, 600, 600, 600, 250, 150, 50]
  kp_compliant: [60, 60, 60, 60, 25, 15, 5]
  kd: [16.66, 28.21, 22.26, 21.14, 3.01, 2.38, 0.77]
  k_torque: [1, 1, 1, 1, 1, 1, 1]
  k_velocity: [6, 6, 6, 6, 1, 1, 1]
  tau_max: [87, 87, 87, 87, 12, 12, 12]
  estop_speed: 0.01
  estop_band: 0.3

# recognizer: Table 2 of the paper (calibration/paper-dcra.yaml) except a = 0.8 instead of 0.99.
#   Why: with a = 0.99 the second tap's *sampled* peak must be within 1 % of the first on the
#   receptor joint. In the simulated Panda the observer's 20 ms lag and the 100 Hz sampling alone
#   move a tap's sampled peak by up to ~3 % with the tap's phase against the sample grid (a tap
#   5 ms off the grid: 7.09 -> 6.90 Nm), and a human's two taps differ by more than that. The
#   shipped scenario (datasets/scenarios/paper-section3c.yaml) meets a = 0.99 only because its
#   taps are scripted equal and on the grid; with human-like variation (interval 0.12-0.28 s,
#   second tap 85-110 % of the first, random phase) a = 0.99 misses true double taps and a = 0.8
#   does not (tests/sim/scenario_test.cpp, HumanVariationNeedsALowerA). The paper's reason for a
#   high a, rejecting the resonance after a single tap, does not bind here: the momentum
#   observer inverts exactly the simulated link dynamics, so the joints' ringing (visible in
#   tau_J) does not reach tau_ext (docs/simulator.md).
recognizer:
  c1: [8, 8, 4, 4, 2, 2, 1]  # first-peak threshold per joint [Nm]
  a: 0.8  # second-peak scale, c2 = a * p1 [-]
  t1: 0.1  # earliest tap interval [s]
  t2: 0.3  # latest tap interval [s]
  s: 0.1  # zero-speed / zero-force window [s]
  e_v: 0.5  # zero-speed threshold, integral of |dq| over s [deg]
  e_f: 0.5  # zero-force threshold, integral of |tau_ext| over s [Nm s]
  dip: 1  # |f_k| must fall below dip * c1_k between taps [-]
