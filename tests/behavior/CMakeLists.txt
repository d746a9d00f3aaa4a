# Behaviour tests (owned with libs/behavior): the Fig. 10 and Fig. 11 state machines on synthetic
# host samples, the trajectory file and filter, the timeline writers, the open-loop audit.
dteach_add_test(behavior teaching DEPS dteach::behavior)
dteach_add_test(behavior teaching_sets DEPS dteach::behavior)
dteach_add_test(behavior playback DEPS dteach::behavior)
# GCC 12 reports false -Wmaybe-uninitialized inside std::vector for the PlaybackParams
# temporaries of this test (the vector is value-initialized by its default member initializer).
target_compile_options(test_behavior_playback PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
dteach_add_test(behavior trajectory DEPS dteach::behavior nlohmann_json::nlohmann_json)
dteach_add_test(behavior defaults DEPS dteach::behavior)
# `dteach teach` then `dteach replay` on its trajectory (the README example), the open-loop
# audit, and the refusals (existing output, a log that is not a trajectory, no scenario).
add_test(NAME behavior.teach_replay_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/teach_replay_cli -P ${CMAKE_CURRENT_SOURCE_DIR}/teach_replay_cli.cmake)
set_tests_properties(behavior.teach_replay_cli PROPERTIES LABELS behavior)
