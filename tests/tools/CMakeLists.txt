# End-to-end tests of the dteach binary: arguments, stdout/stderr, exit codes, files left behind.
dteach_add_test(tools cli DEPS dteach::log dteach::model nlohmann_json::nlohmann_json dteach::model_kdl_reference)
target_compile_definitions(test_tools_cli PRIVATE DTEACH_EXE="$<TARGET_FILE:dteach>")
# The test runs the binary, so `ctest` after building the test must find it current.
add_dependencies(test_tools_cli dteach)
# `dteach <sub> --help` of every subcommand: shared options share their metavar; one default style;
# README's command table names only options --help lists, and every range option.
dteach_add_test(tools help)
target_compile_definitions(test_tools_help PRIVATE DTEACH_EXE="$<TARGET_FILE:dteach>")
add_dependencies(test_tools_help dteach)
# Full disk: mounts a 2 MiB tmpfs (skipped, exit 77, where the test cannot mount one).
add_test(NAME tools.disk_full COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/disk_full.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(tools.disk_full PROPERTIES SKIP_RETURN_CODE 77 LABELS tools RUN_SERIAL TRUE)
# A file size limit (ulimit -f): one line naming the output, no crash, nothing left.
add_test(NAME tools.size_limit COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/size_limit.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(tools.size_limit PROPERTIES LABELS tools)
# SIGINT / SIGTERM mid-run: no output, no temporary left.
add_test(NAME tools.interrupt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/interrupt.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(tools.interrupt PROPERTIES LABELS tools)
# Issue 21's output rule, standard-output checks and number checks for every subcommand.
add_test(NAME tools.outputs_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/outputs_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/outputs_cli.cmake)
set_tests_properties(tools.outputs_cli PROPERTIES LABELS tools)
# --progress: a bar on stderr ending at 100%, and the same stdout and files as without it.
add_test(NAME tools.progress_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/progress_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/progress_cli.cmake)
set_tests_properties(tools.progress_cli PROPERTIES LABELS tools)
# --compression none / deflate:9 / lz4 round trips through convert; zstd without its plugin.
add_test(NAME tools.compression_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach>
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/compression_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/compression_cli.cmake)
set_tests_properties(tools.compression_cli PROPERTIES LABELS tools)
# recognize / report with per-state sets (recognizer.force_free:) against one without them.
dteach_add_test(tools recognize_sets_cli DEPS nlohmann_json::nlohmann_json)
target_compile_definitions(test_tools_recognize_sets_cli PRIVATE DTEACH_EXE="$<TARGET_FILE:dteach>")
add_dependencies(test_tools_recognize_sets_cli dteach)
find_package(Git QUIET)
add_test(NAME tools.version_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DVERSION=${PROJECT_VERSION} -DGIT=${GIT_EXECUTABLE}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version_cli.cmake)
set_tests_properties(tools.version_cli PROPERTIES LABELS tools)
