# The Franka Hand (Franka Emika's parallel gripper) as a payload on the Panda's flange, for
# `--payload calibration/payloads/franka-hand.yaml` (the same numbers are built in as
# `--payload franka-hand`; tests/model/payload_test.cpp checks that they agree).
#
# Source: franka_description (github.com/frankaemika/franka_ros, franka_description/robots/
# common/inertial.yaml, entry `hand`): mass 0.73 kg, CoM (-0.01, 0, 0.03) m and inertia
# diag(0.001, 0.0025, 0.0017) kg m^2 about the CoM, in the panda_hand frame. The same package
# mounts panda_hand on panda_link8 (the flange) rotated by -pi/4 about z, so in the flange frame
# (libfranka's F_x_Cload / I_load frame): CoM = Rz(-pi/4) (-0.01, 0, 0.03) and I = Rz I Rz^T.
# The fingers (2 x 0.015 kg) are not included. docs/model.md "Payload".
payload:
  name: "franka-hand"
  mass: 0.73  # [kg]
  com: [-0.007071067811865475, 0.007071067811865475, 0.03]  # centre of mass, flange frame [m]
  inertia: {ixx: 0.00175, ixy: 0.00075, ixz: 0, iyy: 0.00175, iyz: 0, izz: 0.0017}  # about the CoM, flange axes [kg m^2]
