# One binary, one file per subcommand; every file is thin (parse, call libs/, print).
add_executable(dteach main.cpp common.cpp output_plan.cpp estimate.cpp inspect.cpp convert.cpp recognize.cpp score.cpp synth.cpp
  synth_dataset.cpp synth_excitation.cpp synth_realism.cpp teach.cpp replay.cpp tune.cpp identify.cpp report.cpp)
target_link_libraries(dteach PRIVATE dteach::log dteach::estimator dteach::recognizer dteach::scoring dteach::sim
  dteach::behavior dteach::tuning dteach::identification dteach::report
  CLI11::CLI11 nlohmann_json::nlohmann_json)
dteach_warnings(dteach)
# CLI11 is a large header every subcommand file parses: unity batches parse it once per batch.
set_target_properties(dteach PROPERTIES UNITY_BUILD ${DTEACH_UNITY_BUILD})
# `dteach --version`: the project version, plus `git describe` of the checkout as it is at build
# time (version.cmake runs at every build and rewrites version.cpp only when the text changes).
find_package(Git QUIET)
set(dteach_version_cpp ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_custom_target(dteach_version
  COMMAND ${CMAKE_COMMAND} -DVERSION=${PROJECT_VERSION} -DSRC=${PROJECT_SOURCE_DIR}
          -DGIT=${GIT_EXECUTABLE} -DOUT=${dteach_version_cpp}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${dteach_version_cpp}
  COMMENT "dteach --version from git describe" VERBATIM)
target_sources(dteach PRIVATE ${dteach_version_cpp})
target_include_directories(dteach PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# Its own small object: a new describe recompiles this file alone, not a unity batch.
set_source_files_properties(${dteach_version_cpp} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
add_dependencies(dteach dteach_version)
# The shipped data (calibration/, datasets/scenarios/; installed by the top-level CMakeLists.txt):
# found relative to the executable once installed, so the prefix can move; the source tree is
# the fallback of a binary run from its build tree.
file(RELATIVE_PATH dteach_data_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/dteach)
target_compile_definitions(dteach PRIVATE
  DTEACH_DATA_FROM_BINDIR="${dteach_data_from_bindir}" DTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS dteach RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
