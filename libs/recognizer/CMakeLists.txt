# The recognizer needs no robot model: only the log model and YAML for its calibration files.
dteach_add_library(recognizer
  SOURCES src/recognizer.cpp src/params.cpp src/params_io.cpp
  PUBLIC_DEPS dteach::log
  PRIVATE_DEPS yaml-cpp)
