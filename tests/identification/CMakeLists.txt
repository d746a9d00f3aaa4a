# Identification tests (docs/identification.md).
dteach_add_test(identification regressor DEPS dteach::identification dteach::sim dteach::model_kdl_reference)
dteach_add_test(identification identify DEPS dteach::identification dteach::sim)
dteach_add_test(identification identify_report DEPS dteach::identification dteach::recognizer
                nlohmann_json::nlohmann_json)
dteach_add_test(identification excitation DEPS dteach::identification dteach::sim dteach::model_kdl_reference)
# `dteach synth excitation` + `dteach identify` + `dteach estimate` end to end.
add_test(NAME identification.identify_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/identify_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/identify_cli.cmake)
set_tests_properties(identification.identify_cli PROPERTIES LABELS identification)
dteach_add_test(identification base_parameters DEPS dteach::identification)
dteach_add_test(identification identify_real DEPS dteach::identification dteach::sim)
dteach_add_test(identification identify_threads DEPS dteach::identification dteach::sim)
dteach_add_test(identification identify_payload DEPS dteach::identification dteach::sim)
# identify --payload-only, then estimate with the identified payload file.
add_test(NAME identification.payload_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/payload_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/payload_cli.cmake)
set_tests_properties(identification.payload_cli PROPERTIES LABELS identification)
