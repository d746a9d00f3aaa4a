# Threshold tuning of the recognizer with Ceres from labelled logs (docs/tuning.md): episodes,
# a smooth surrogate of the recognizer, the multi-start search and its report. The logs come from
# anywhere (recorded or `dteach synth`); tuning needs no simulator and no robot model.
dteach_add_library(tuning
  SOURCES src/tune.cpp src/tune_run.cpp src/tune_episodes.cpp src/tune_surrogate.cpp src/tune_search.cpp
          src/tune_margin.cpp src/tune_report.cpp src/tune_states.cpp src/tune_window.cpp
          src/tune_prior.cpp
  PUBLIC_DEPS dteach::recognizer dteach::scoring dteach::log
  PRIVATE_DEPS Ceres::ceres yaml-cpp nlohmann_json::nlohmann_json)
