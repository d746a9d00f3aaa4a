# The teaching and playback state machines (paper Section IV, Figs. 10 and 11), their default
# parameters, their timeline and the taught-trajectory file. Needs the recognizer and the
# controller's mode vocabulary, no robot model and no simulator.
dteach_add_library(behavior
  SOURCES src/events.cpp src/trajectory.cpp src/teaching.cpp src/playback.cpp src/audit.cpp
          src/defaults.cpp
  PUBLIC_DEPS dteach::recognizer dteach::controller dteach::log
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
