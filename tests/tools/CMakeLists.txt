# End-to-end tests of the dteach binary: arguments, stdout/stderr, exit codes, files left behind.
dteach_add_test(tools cli DEPS dteach::log dteach::model nlohmann_json::nlohmann_json)
target_compile_definitions(test_tools_cli PRIVATE DTEACH_EXE="$<TARGET_FILE:dteach>")
# The test runs the binary, so `ctest` after building the test must find it current.
add_dependencies(test_tools_cli dteach)
# Issue 21's output rule, standard-output checks and number checks for every subcommand.
add_test(NAME tools.outputs_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/outputs_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs_cli.cmake)
set_tests_properties(tools.outputs_cli PROPERTIES LABELS tools)
