# libfranka's logToCSV (franka/log.h): the CSV of franka::Record entries, e.g. the last control
# cycles a ControlException carries (ControlException::log). Header, from libfranka's src/log.cpp
# (0.x) and src/logging/robot_state_log.cpp (newer releases; same names without the spaces):
#   time, success_rate, state.q[0..6], state.q_d[0..6], state.dq[0..6], state.dq_d[0..6],
#   state.tau_J[0..6], state.tau_ext_hat_filtered[0..6], cmd.q_d[0..6], cmd.dq_d[0..6],
#   cmd.O_T_EE_d[0..15], cmd.O_dP_EE_d[0..5], cmd.tau_J_d[0..6]
# `time` is RobotState::time in ms since the robot started (Duration::toMSec); kept as the time
# base (in s), so labels written against the file's own times stay valid.
# tau_ext_hat_filtered becomes tau_ext with the opposite sign (docs/formats.md, "Column
# presets", says why).
columns:
  description: libfranka logToCSV / franka::Record CSV
  robot: panda
  time: {column: time, unit: ms, origin: keep}
  first_index: 0
  q: "state.q[{j}]"
  dq: "state.dq[{j}]"
  tau_J: "state.tau_J[{j}]"
  tau_ext: {pattern: "state.tau_ext_hat_filtered[{j}]", sign: -1}
  ignore: [success_rate, "state.q_d[*]", "state.dq_d[*]", "cmd.*"]
