# The double-tap recognizer (Algorithm 1): the algorithm, its parameters and their YAML, event
# reports. It knows no robot model and no log file (running it over logs: dteach::scoring).
dteach_add_library(recognizer
  SOURCES src/recognizer.cpp src/block.cpp src/params.cpp src/params_io.cpp src/param_sets.cpp src/report.cpp src/offset.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
# src/row.hpp's four-wide generic vectors live only in registers of always-inlined code (no call
# passes one), so GCC's note that passing them would change the ABI without AVX does not apply.
target_compile_options(dteach_recognizer PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-psabi>)
