dteach_add_library(scoring
  SOURCES src/scoring.cpp
  PUBLIC_DEPS dteach::recognizer
  PRIVATE_DEPS nlohmann_json::nlohmann_json yaml-cpp)
