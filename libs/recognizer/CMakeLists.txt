# The recognizer needs no robot model: only the log model, YAML for its calibration files and
# JSON for machine-readable event listings.
dteach_add_library(recognizer
  SOURCES src/recognizer.cpp src/params.cpp src/params_io.cpp src/report.cpp
  PUBLIC_DEPS dteach::log
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
