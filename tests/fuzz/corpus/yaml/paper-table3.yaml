# Playback with a collision, Section V / Figs. 13-15 / Table 3 of Ren et al., on the simulated
# Panda. It is used two ways:
#
# 1. Behaviour in closed loop (`dteach replay TRAJ.h5 --scenario` this file; the Table 3 golden
#    test in tests/sim/session_test.cpp): the playback state machine commands the robot and the
#    scripted `mode:` / `move:` entries below are overridden. The trajectory is the one taught by
#    datasets/scenarios/teach-example.yaml, whose path crosses the human's arm (the sphere):
#      0 s      back to the start, then tracking                               Table 3: 0-1-2
#      ~2.0 s   the flange hits the arm: |tau_ext| over its threshold -> e-stop        2
#      ~2.1 s   velocities zero -> compliant, request to clear                         2-3
#      3.5 s    the human withdraws the arm (the obstacle disappears)
#      5.0 s    the human pushes the robot (8 N): it yields in proportion            3-4
#      8.5 s    released: back to the equilibrium                                      4
#      10.0 s   double tap: restart, back to the break point, tracking                 5
#      ~13 s    end of the trajectory: stop                                            6
# 2. Scripted (no behaviour; `dteach synth scenario`, tests/sim/scenario_test.cpp): the same
#    physical events with the modes scripted and the trajectory a joint-space move:
#      0.5 s    trajectory tracking (position mode, joint-space minimum-jerk move)
#      2.37 s   the flange hits the human's arm (a sphere): spike in the contact torque
#      2.40 s   emergency stop (scripted ~30 ms after the contact, the detection latency);
#               the velocities reduce to zero and the controller hands over to compliant
#      3.5 s    the human moves the arm away; 5.0 s push; 8.4 s released
#      10.0 s   double tap: restart, locked, tracking to the end of the trajectory
name: paper-table3
seed: 1
duration_s: 17
initial_q: [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
timeline:
  - {at: 0.0, mode: position}
  - {at: 0.5, move: {q: [0.6, -0.485, 0.0, -2.656, 0.0, 1.571, 0.785], duration_s: 4.0}}
  - at: 0.0
    obstacle: {shape: sphere, origin: [0.33, 0.12, 0.45], radius: 0.06, stiffness: 20000, damping: 200,
               until: 3.5, touch: [{link: panda_link7, point: [0, 0, 0.1]}, {link: panda_link6, point: [0, 0, 0]}]}
  - {at: 2.4, mode: emergency_stop}
  - {at: 3.0, mode: compliant}   # the behaviour layer acknowledges the hand-over (q_eq kept)
  - at: 5.0
    push: {link: panda_link7, point: [0, 0, 0.1], direction: [0, -1, 0], ramp_s: 0.5, plateau_s: 2.5, peak_n: 8, fluctuation: 0.05}
  - at: 10.0
    double_tap: {link: panda_link3, point: [0, 0, 0.1], direction: [0, 1, 0], duration_s: 0.05, peak_n: 70, interval_s: 0.2, second_ratio: 1.0}
  - {at: 10.6, mode: position}
  - {at: 11.0, move: {q: [0.6, -0.485, 0.0, -2.656, 0.0, 1.571, 0.785], duration_s: 4.0}}
