# `dteach report` (libs/report): the decimation against a brute-force rule, the page's data
# block, and the page in a real headless browser (Debian's chromium; skipped, exit 77, when it
# is absent or the build has no uPlot, with the reason on stdout).
dteach_add_test(report decimate DEPS dteach::report)
find_package(ZLIB REQUIRED)
dteach_add_test(report page DEPS dteach::report nlohmann_json::nlohmann_json ZLIB::ZLIB)
find_program(DTEACH_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME report.browser
  COMMAND ${DTEACH_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.py $<TARGET_FILE:dteach>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/browser)
set_tests_properties(report.browser PROPERTIES SKIP_RETURN_CODE 77 LABELS report)
# The README's commands: `dteach report datasets/ci`, and teach -> replay -> report.
add_test(NAME report.readme_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/readme_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/readme_cli.cmake)
set_tests_properties(report.readme_cli PROPERTIES LABELS report)
