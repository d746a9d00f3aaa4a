# A valid but probably mistaken parameter is run, with one warning line naming it and why
# (issue: `a > 1` was accepted with no word); the Table 2 defaults give no warning.
execute_process(COMMAND ${DTEACH} recognize ${SRC}/datasets/demo/demo.csv --set a=1.2
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
if(NOT rc EQUAL 0 OR NOT e MATCHES "^dteach: warning: recognizer a = 1.2 >= 1: c2 = a p1 is at least the first peak")
  message(FATAL_ERROR "a = 1.2: expected exit 0 and the warning, got ${rc}: ${e}")
endif()
execute_process(COMMAND ${DTEACH} recognize ${SRC}/datasets/demo/demo.csv
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
if(NOT rc EQUAL 0 OR NOT e STREQUAL "")
  message(FATAL_ERROR "defaults: expected exit 0 and no stderr, got ${rc}: ${e}")
endif()
