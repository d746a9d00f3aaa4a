# Recognizer tuning tests (docs/tuning.md).
dteach_add_test(tuning tune DEPS dteach::tuning dteach::sim)
# GCC 12 reports false -Wmaybe-uninitialized inside std::vector for the TuneOptions temporaries.
target_compile_options(test_tuning_tune PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
dteach_add_test(tuning tune_run DEPS dteach::tuning dteach::sim)
target_compile_options(test_tuning_tune_run PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
target_include_directories(test_tuning_tune_run PRIVATE ${PROJECT_SOURCE_DIR}/libs/tuning/src)
dteach_add_test(tuning tune_episodes DEPS dteach::tuning)
# The surrogate's header is private to libs/tuning: visible to this test only.
target_include_directories(test_tuning_tune_episodes PRIVATE ${PROJECT_SOURCE_DIR}/libs/tuning/src)
# `dteach synth signals` + `dteach tune` + `dteach score` end to end, and the CLI's refusals.
add_test(NAME tuning.tune_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tune_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_cli.cmake)
set_tests_properties(tuning.tune_cli PROPERTIES LABELS tuning)
dteach_add_test(tuning tune_margin DEPS dteach::tuning dteach::sim)
target_compile_options(test_tuning_tune_margin PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
target_include_directories(test_tuning_tune_margin PRIVATE ${PROJECT_SOURCE_DIR}/libs/tuning/src)
# `dteach synth signals` generalization flags and `dteach tune --margin` (issue #20).
add_test(NAME tuning.margin_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/margin_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/margin_cli.cmake)
set_tests_properties(tuning.margin_cli PROPERTIES LABELS tuning)
dteach_add_test(tuning tune_states DEPS dteach::tuning)
target_compile_options(test_tuning_tune_states PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
# `dteach tune --per-state`, then `score` and `teach` with the two sets.
add_test(NAME tuning.tune_states_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tune_states_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_states_cli.cmake)
set_tests_properties(tuning.tune_states_cli PROPERTIES LABELS tuning)
dteach_add_test(tuning tune_decay DEPS dteach::tuning)
target_include_directories(test_tuning_tune_decay PRIVATE ${PROJECT_SOURCE_DIR}/libs/tuning/src)
target_compile_options(test_tuning_tune_decay PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
dteach_add_test(tuning tune_prior DEPS dteach::tuning)
# `dteach tune --c2-mode decay`: tau_r from the transmission, the tuned floor, the refusals.
add_test(NAME tuning.tune_decay_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tune_decay_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_decay_cli.cmake)
set_tests_properties(tuning.tune_decay_cli PROPERTIES LABELS tuning)
dteach_add_test(tuning tune_window DEPS dteach::tuning)
target_include_directories(test_tuning_tune_window PRIVATE ${PROJECT_SOURCE_DIR}/libs/tuning/src)
target_compile_options(test_tuning_tune_window PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
# `dteach tune --tune-window on`: dip and s within their bounds in every output; the refusals.
add_test(NAME tuning.tune_window_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tune_window_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_window_cli.cmake)
set_tests_properties(tuning.tune_window_cli PROPERTIES LABELS tuning)
# The README's generalization lines: 8 generated logs tuned in decay mode, the held-out set at
# #20's target (0 FP, F1 >= 0.98).
add_test(NAME tuning.tune_generalization_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/tune_generalization_cli
          -P ${CMAKE_CURRENT_SOURCE_DIR}/tune_generalization_cli.cmake)
set_tests_properties(tuning.tune_generalization_cli PROPERTIES LABELS tuning)
# The shipped calibrations reproduce from the commands they record.
add_test(NAME tuning.calibrations_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/calibrations_cli
          -P ${CMAKE_CURRENT_SOURCE_DIR}/calibrations_cli.cmake)
set_tests_properties(tuning.calibrations_cli PROPERTIES LABELS tuning)
