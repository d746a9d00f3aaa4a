# Seeded generators of labelled joint logs: the signal-level generator (signals_*.cpp) and the
# physical simulator (flexible-joint arm, closed loop with controller and observer, interactions,
# scenarios; docs/simulator.md).

# calibration/panda-sim.yaml (the simulator's controller gains) is compiled in, so the default
# ClosedLoopOptions need no file at run time; editing it re-runs the configure step.
set(_sim_yaml ${PROJECT_SOURCE_DIR}/calibration/panda-sim.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_sim_yaml})
file(READ ${_sim_yaml} DTEACH_PANDA_SIM_YAML)
string(FIND "${DTEACH_PANDA_SIM_YAML}" ")dteach_sim_yaml\"" _hit)
if(NOT _hit EQUAL -1)
  message(FATAL_ERROR "${_sim_yaml}: contains the raw-string delimiter ')dteach_sim_yaml\"'")
endif()
configure_file(src/sim_calibration.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/sim_calibration.cpp @ONLY)
# The realism profile `panda` (calibration/realism/panda.yaml, docs/simulator.md) likewise.
set(_realism_yaml ${PROJECT_SOURCE_DIR}/calibration/realism/panda.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_realism_yaml})
file(READ ${_realism_yaml} DTEACH_PANDA_REALISM_YAML)
configure_file(src/realism_profile.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/realism_profile.cpp @ONLY)

dteach_add_library(sim
  SOURCES src/signals_options.cpp src/signals_io.cpp src/signals_episodes.cpp
          src/signals_generate.cpp src/signals_report.cpp src/arm.cpp src/closed_loop.cpp
          src/interactions.cpp src/scenario_load.cpp src/scenario_validate.cpp src/scenario_run.cpp
          src/dataset.cpp src/dataset_options.cpp src/session.cpp src/realism.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/sim_calibration.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/realism_profile.cpp
  PUBLIC_DEPS dteach::log dteach::model dteach::controller dteach::estimator dteach::behavior
              dteach::recognizer
  PRIVATE_DEPS yaml-cpp)
