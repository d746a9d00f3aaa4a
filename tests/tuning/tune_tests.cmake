# Recognizer tuning tests.
dteach_add_test(tuning tune DEPS dteach::tuning)
target_sources(test_tuning_tune PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tune_episodes_test.cpp)
