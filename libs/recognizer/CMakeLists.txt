# The double-tap recognizer (Algorithm 1): the algorithm, its parameters and their YAML, event
# reports. It knows no robot model and no log file (running it over logs: dteach::scoring).
dteach_add_library(recognizer
  SOURCES src/recognizer.cpp src/block.cpp src/simd.cpp src/params.cpp src/params_io.cpp src/param_sets.cpp src/report.cpp src/offset.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS yaml-cpp nlohmann_json::nlohmann_json)
# Bit-identical events on every path (step(), the SSE2 and AVX2 block forms) need each product
# and sum rounded on its own, whatever -march a build adds: no fused multiply-add contraction.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(dteach_recognizer PRIVATE -ffp-contract=off)
endif()
