# One binary, one file per subcommand; every file is thin (parse, call libs/, print).
add_executable(dteach main.cpp common.cpp estimate.cpp inspect.cpp convert.cpp recognize.cpp score.cpp synth.cpp
  synth_dataset.cpp synth_excitation.cpp teach.cpp replay.cpp tune.cpp identify.cpp)
target_link_libraries(dteach PRIVATE dteach::log dteach::estimator dteach::recognizer dteach::scoring dteach::sim
  dteach::behavior dteach::tuning
  CLI11::CLI11 nlohmann_json::nlohmann_json)
dteach_warnings(dteach)
install(TARGETS dteach RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
