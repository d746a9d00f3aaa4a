# The double-tap recognizer (Algorithm 1): the algorithm, its parameters and their YAML, event
# reports. It knows no robot model and no log file (running it over logs: dteach::scoring).
dteach_add_library(recognizer
  SOURCES src/recognizer.cpp src/block.cpp src/simd.cpp src/params.cpp src/params_io.cpp src/param_sets.cpp src/report.cpp src/offset.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
