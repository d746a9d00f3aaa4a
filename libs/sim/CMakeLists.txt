dteach_add_library(sim
  SOURCES src/signals.cpp
  PUBLIC_DEPS dteach::log
  PRIVATE_DEPS yaml-cpp)
