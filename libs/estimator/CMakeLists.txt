# Contact-torque estimation (static model inversion, generalized-momentum observer) over the robot
# model; fills the tau_ext channel of joint logs.
dteach_add_library(estimator SOURCES src/estimator.cpp PUBLIC_DEPS dteach::model dteach::log)
