dteach_add_test(estimator estimator DEPS dteach::estimator dteach::model_kdl_reference)
dteach_add_test(estimator estimate_log DEPS dteach::estimator dteach::model_kdl_reference)
# End to end: a payload missing from the observer and standstill offsets vs --payload and
# --zero-offset (the README's lines; tests/estimator/payload_offset_cli.cmake).
find_program(DTEACH_PYTHON3 python3 REQUIRED)
add_test(NAME estimator.payload_offset_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/payload_offset_cli -DPYTHON=${DTEACH_PYTHON3}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/payload_offset_cli.cmake)
set_tests_properties(estimator.payload_offset_cli PROPERTIES LABELS estimator)
