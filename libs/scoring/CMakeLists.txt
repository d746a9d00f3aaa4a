# The recognizer run over logs (recognize.hpp) and its events scored against their labels.
dteach_add_library(scoring
  SOURCES src/recognize.cpp src/recognize_sets.cpp src/scoring.cpp src/score_report.cpp
  PUBLIC_DEPS dteach::recognizer dteach::log
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp)
