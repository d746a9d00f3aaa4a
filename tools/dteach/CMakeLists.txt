# One binary, one file per subcommand; every file is thin (parse, call libs/, print).
add_executable(dteach main.cpp common.cpp output_plan.cpp estimate.cpp inspect.cpp convert.cpp recognize.cpp score.cpp synth.cpp
  synth_dataset.cpp synth_excitation.cpp synth_realism.cpp teach.cpp replay.cpp tune.cpp identify.cpp report.cpp)
target_link_libraries(dteach PRIVATE dteach::log dteach::estimator dteach::recognizer dteach::scoring dteach::sim
  dteach::behavior dteach::tuning dteach::identification dteach::report
  CLI11::CLI11 nlohmann_json::nlohmann_json)
dteach_warnings(dteach)
# CLI11 is a large header every subcommand file parses: unity batches parse it once per batch.
set_target_properties(dteach PROPERTIES UNITY_BUILD ${DTEACH_UNITY_BUILD})
# `dteach --version`: the project version, plus `git describe` of the checkout at configure time
# (absent from a source tarball).
set(dteach_version ${PROJECT_VERSION})
find_package(Git QUIET)
if(Git_FOUND AND EXISTS ${PROJECT_SOURCE_DIR}/.git)
  execute_process(COMMAND ${GIT_EXECUTABLE} describe --always --dirty --tags
                  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE describe
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE describe_failed)
  if(NOT describe_failed AND describe)
    string(APPEND dteach_version " (${describe})")
  endif()
endif()
# The shipped data (calibration/, datasets/scenarios/; installed by the top-level CMakeLists.txt):
# found relative to the executable once installed, so the prefix can move; the source tree is
# the fallback of a binary run from its build tree.
file(RELATIVE_PATH dteach_data_from_bindir ${CMAKE_INSTALL_FULL_BINDIR}
     ${CMAKE_INSTALL_FULL_DATADIR}/dteach)
target_compile_definitions(dteach PRIVATE DTEACH_VERSION="${dteach_version}"
  DTEACH_DATA_FROM_BINDIR="${dteach_data_from_bindir}" DTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(TARGETS dteach RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
