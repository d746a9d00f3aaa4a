dteach_add_test(scoring scoring DEPS dteach::scoring nlohmann_json::nlohmann_json)
# A directory with good and bad logs: all-or-nothing by default, --keep-going scores the rest.
add_test(NAME scoring.keep_going COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/keep_going.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(scoring.keep_going PROPERTIES LABELS scoring)
# score --threads: identical output and errors for 1 and 2 threads.
add_test(NAME scoring.threads COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/threads.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(scoring.threads PROPERTIES LABELS scoring)
dteach_add_test(scoring score_sets DEPS dteach::scoring nlohmann_json::nlohmann_json)
dteach_add_test(scoring recognize_sets DEPS dteach::scoring)
dteach_add_test(scoring memory_score DEPS dteach::scoring)
