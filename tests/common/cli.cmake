# Helpers for the end-to-end CLI scripts (run with cmake -P; DTEACH = the dteach binary).
#
# dteach_run(ARGS...): runs `dteach ARGS...`, fails the test unless it exits 0; sets `out` and
# `err` in the caller's scope.
function(dteach_run)
  execute_process(COMMAND ${DTEACH} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "dteach ${ARGN} failed (${rc}): ${o}${e}")
  endif()
  set(out "${o}" PARENT_SCOPE)
  set(err "${e}" PARENT_SCOPE)
endfunction()

# dteach_refused(PATTERN ARGS...): `dteach ARGS...` must be a refusal: exit 2 and exactly one
# stderr line `dteach: error: ...` matching the regular expression PATTERN.
function(dteach_refused pattern)
  execute_process(COMMAND ${DTEACH} ${ARGN} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
  string(REGEX MATCHALL "\n" lines "${e}")
  list(LENGTH lines n)
  if(NOT rc EQUAL 2 OR NOT n EQUAL 1 OR NOT e MATCHES "^dteach: error: .*${pattern}")
    message(FATAL_ERROR "dteach ${ARGN}: expected exit 2 and one line matching '${pattern}', got "
                        "${rc} and ${n} lines: ${e}")
  endif()
endfunction()

# dteach_same_files(A B WHAT) / dteach_different_files(A B WHAT): fail the test, naming WHAT and
# both files, unless A and B are byte-identical / differ.
function(dteach_same_files a b what)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${a} ${b} RESULT_VARIABLE differ)
  if(NOT differ EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} and ${b} differ")
  endif()
endfunction()
function(dteach_different_files a b what)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${a} ${b} RESULT_VARIABLE differ)
  if(differ EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} and ${b} are identical")
  endif()
endfunction()
