# Identification tests (docs/identification.md).
dteach_add_test(tuning identify_regressor DEPS dteach::tuning)
dteach_add_test(tuning identify DEPS dteach::tuning)
dteach_add_test(tuning excitation DEPS dteach::tuning)
# `dteach synth excitation` + `dteach identify` + `dteach estimate` end to end.
add_test(NAME tuning.identify_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/identify_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/identify_cli.cmake)
set_tests_properties(tuning.identify_cli PROPERTIES LABELS tuning)
