# sensor_msgs/JointState (e.g. /joint_states, /franka_state_controller/joint_states) exported
# with `rostopic echo -p TOPIC > file.csv`: `%time`, `field.header.seq`, `field.header.stamp`
# (ns since the epoch), `field.header.frame_id`, `field.name0..`, `field.position0..`,
# `field.velocity0..`, `field.effort0..`. Effort is the measured joint torque, so it becomes
# tau_J (a JointState has no external torque: run `dteach estimate` to get tau_ext).
# Joints are taken in column order; a /joint_states that also carries the gripper's finger
# joints has 9: map `dof: 7` in your own map, or record the arm's own topic.
columns:
  description: sensor_msgs/JointState topic exported with rostopic echo -p
  time: {column: field.header.stamp, unit: ns, origin: auto}
  first_index: 0
  q: "field.position{j}"
  dq: "field.velocity{j}"
  tau_J: "field.effort{j}"
  ignore: ["%time", "field.header.seq", "field.header.frame_id", "field.name*"]
