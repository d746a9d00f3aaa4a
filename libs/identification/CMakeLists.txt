# Identification of the robot's dynamic parameters from excitation logs (docs/identification.md):
# the inertial regressor, signal conditioning, the Ceres problems, and the design of excitation
# trajectories that the closed-loop simulator runs.
dteach_add_library(identification
  SOURCES src/identify_options.cpp src/identify_problem.cpp src/identify.cpp
          src/identify_report.cpp src/identify_data.cpp src/regressor.cpp src/filter.cpp
          src/excitation.cpp src/base_parameters.cpp src/identify_inertial.cpp
          src/identify_payload.cpp
  PUBLIC_DEPS dteach::model dteach::log
  PRIVATE_DEPS dteach::estimator dteach::sim dteach::recognizer Ceres::ceres yaml-cpp
               nlohmann_json::nlohmann_json)
