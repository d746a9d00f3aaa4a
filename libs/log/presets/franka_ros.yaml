# franka_ros's robot state topic (franka_msgs/FrankaState, published by franka_state_controller
# on /franka_state_controller/franka_states) exported with `rostopic echo -p TOPIC > file.csv`:
# columns `%time` (receive time, ns), `field.header.seq`, `field.header.stamp` (ns since the
# epoch), `field.header.frame_id`, then one column per array element of every field with the
# index appended (`field.q0`..`field.q6`, `field.dq0`.., `field.tau_J0`..,
# `field.tau_ext_hat_filtered0`.., `field.robot_mode`, and ~200 others, all ignored).
# tau_ext_hat_filtered becomes tau_ext with the opposite sign, as in the libfranka preset.
# Time: the header stamp, made relative to the first sample (the epoch goes to the metadata).
# robot_mode (FrankaState.msg: OTHER 0, IDLE 1, MOVE 2, GUIDING 3, REFLEX 4, USER_STOPPED 5,
# AUTOMATIC_ERROR_RECOVERY 6) becomes the state column: idle = locked (holding, waiting for a
# command), move = tracking (a controller runs), guiding = force_free (hand guiding), reflex and
# user stop = emergency_stop, the others = closed.
columns:
  description: franka_ros FrankaState topic exported with rostopic echo -p
  robot: panda
  time: {column: field.header.stamp, unit: ns, origin: auto}
  first_index: 0
  q: "field.q{j}"
  dq: "field.dq{j}"
  tau_J: "field.tau_J{j}"
  tau_ext: {pattern: "field.tau_ext_hat_filtered{j}", sign: -1}
  state:
    column: field.robot_mode
    values: {"0": closed, "1": locked, "2": tracking, "3": force_free, "4": emergency_stop,
             "5": emergency_stop, "6": closed}
  ignore: ["%time", "field.*"]
