# Offline fitting with Ceres: the recognizer thresholds from labelled logs (tune_sources.cmake)
# and the robot's dynamic parameters from excitation logs (identify_sources.cmake). At the top of
# the dependency graph: it uses the recognizer, scoring, the model and the simulator.
set(DTEACH_TUNE_SOURCES)
set(DTEACH_IDENTIFY_SOURCES)
include(${CMAKE_CURRENT_SOURCE_DIR}/tune_sources.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/identify_sources.cmake)
dteach_add_library(tuning
  SOURCES ${DTEACH_TUNE_SOURCES} ${DTEACH_IDENTIFY_SOURCES}
  PUBLIC_DEPS dteach::recognizer dteach::scoring dteach::model dteach::sim dteach::log
  PRIVATE_DEPS Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json)
