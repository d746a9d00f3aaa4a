dteach_add_test(sim signals_options DEPS dteach::sim)
dteach_add_test(sim signals_io DEPS dteach::sim)
dteach_add_test(sim signals_generate DEPS dteach::sim)
dteach_add_test(sim signals_episodes DEPS dteach::sim)
dteach_add_test(sim signals_report DEPS dteach::sim)
dteach_add_test(sim signals_generalization DEPS dteach::sim dteach::log)
dteach_add_test(sim arm DEPS dteach::sim dteach::model_kdl_reference)
dteach_add_test(sim closed_loop DEPS dteach::sim dteach::model_kdl_reference)
dteach_add_test(sim scenario DEPS dteach::sim dteach::recognizer dteach::scoring dteach::model_kdl_reference)
# The `dteach synth scenario` subcommand end to end (reproducible bytes, recognizer outcome).
add_test(NAME sim.scenario_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/scenario_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/scenario_cli.cmake)
set_tests_properties(sim.scenario_cli PROPERTIES LABELS sim)
# Behaviour in closed loop (libs/sim session.hpp): golden scenarios and safety properties.
dteach_add_test(sim session DEPS dteach::sim dteach::behavior dteach::recognizer)
dteach_add_test(sim safety DEPS dteach::sim dteach::behavior dteach::recognizer dteach::model_kdl_reference)
dteach_add_test(sim dataset DEPS dteach::sim dteach::recognizer dteach::scoring)
# The `dteach synth dataset` subcommand end to end (thread-count independence, progress on
# stderr, refusals, errors).
add_test(NAME sim.dataset_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DOUT=${CMAKE_CURRENT_BINARY_DIR}/dataset_cli
          -P ${CMAKE_CURRENT_SOURCE_DIR}/dataset_cli.cmake)
set_tests_properties(sim.dataset_cli PROPERTIES LABELS sim)
dteach_add_test(sim realism DEPS dteach::sim)
dteach_add_test(sim yaml_malformed DEPS dteach::sim dteach::recognizer dteach::controller dteach::model)
# Realistic simulation end to end (README's `synth dataset --realism panda` lines, threads,
# profile files, the scenario key).
add_test(NAME sim.realism_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/realism_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/realism_cli.cmake)
set_tests_properties(sim.realism_cli PROPERTIES LABELS sim)
# --realism on synth scenario, teach and closed-loop replay; the FILE lookup.
add_test(NAME sim.realism_option_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/realism_option_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/realism_option_cli.cmake)
set_tests_properties(sim.realism_option_cli PROPERTIES LABELS sim)
