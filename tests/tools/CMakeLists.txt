# End-to-end tests of the dteach binary: arguments, stdout/stderr, exit codes, files left behind.
dteach_add_test(tools cli DEPS dteach::log dteach::model nlohmann_json::nlohmann_json)
target_compile_definitions(test_tools_cli PRIVATE DTEACH_EXE="$<TARGET_FILE:dteach>")
# The test runs the binary, so `ctest` after building the test must find it current.
add_dependencies(test_tools_cli dteach)
