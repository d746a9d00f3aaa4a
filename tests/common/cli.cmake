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

# _dteach_expect_refusal(RC ERR PATTERN WHAT): fails the test, naming WHAT, unless RC is 2 and ERR
# is exactly one line `dteach: error: ...` matching the regular expression PATTERN.
function(_dteach_expect_refusal rc e pattern what)
  string(REGEX MATCHALL "\n" lines "${e}")
  list(LENGTH lines n)
  if(NOT rc EQUAL 2 OR NOT n EQUAL 1 OR NOT e MATCHES "^dteach: error: .*${pattern}")
    message(FATAL_ERROR "${what}: expected exit 2 and one line matching '${pattern}', got "
                        "${rc} and ${n} lines: ${e}")
  endif()
endfunction()

# dteach_refused(PATTERN ARGS...): `dteach ARGS...` must be a refusal: exit 2 and exactly one
# stderr line `dteach: error: ...` matching the regular expression PATTERN.
function(dteach_refused pattern)
  execute_process(COMMAND ${DTEACH} ${ARGN} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
  _dteach_expect_refusal("${rc}" "${e}" "${pattern}" "dteach ${ARGN}")
endfunction()

# dteach_refused_empty(PATTERN OPTION ARGS...): as dteach_refused for `dteach ARGS... OPTION ''`,
# an option given an empty value (an empty element of ARGS would be dropped before dteach).
function(dteach_refused_empty pattern option)
  execute_process(COMMAND ${DTEACH} ${ARGN} ${option} "" RESULT_VARIABLE rc OUTPUT_QUIET
                  ERROR_VARIABLE e)
  _dteach_expect_refusal("${rc}" "${e}" "${pattern}" "dteach ${ARGN} ${option} ''")
endfunction()

# dteach_same_files(A B WHAT) / dteach_different_files(A B WHAT): fail the test, naming WHAT and
# both files, unless both exist and are byte-identical / differ.
function(dteach_compare_files a b result)
  foreach(f ${a} ${b})
    if(NOT EXISTS ${f})
      message(FATAL_ERROR "${f} does not exist")
    endif()
  endforeach()
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${a} ${b} RESULT_VARIABLE differ)
  set(${result} ${differ} PARENT_SCOPE)
endfunction()
function(dteach_same_files a b what)
  dteach_compare_files(${a} ${b} differ)
  if(NOT differ EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} and ${b} differ")
  endif()
endfunction()
function(dteach_different_files a b what)
  dteach_compare_files(${a} ${b} differ)
  if(differ EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} and ${b} are identical")
  endif()
endfunction()

# dteach_different_samples(A B WHAT): the logs of A and B must differ in their samples, not only
# in their metadata: the per-channel ranges `dteach inspect --json` reports for the first log.
function(dteach_different_samples a b what)
  foreach(x a b)
    dteach_run(inspect ${${x}} --json -)
    string(JSON ranges_${x} GET "${out}" 0 ranges)
  endforeach()
  if(ranges_a STREQUAL ranges_b)
    message(FATAL_ERROR "${what}: the samples of ${a} and ${b} have the same ranges")
  endif()
endfunction()

# dteach_stdout_full(ARGS...): `dteach ARGS...` with standard output on /dev/full (every write
# fails) must fail: exit 2 and one stderr line saying so, never a success with the report lost.
function(dteach_stdout_full)
  execute_process(COMMAND ${DTEACH} ${ARGN} RESULT_VARIABLE rc OUTPUT_FILE /dev/full ERROR_VARIABLE e)
  string(REGEX MATCHALL "\n" lines "${e}")
  list(LENGTH lines n)
  if(NOT rc EQUAL 2 OR NOT n EQUAL 1 OR NOT e MATCHES "^dteach: error: cannot write to standard output")
    message(FATAL_ERROR "dteach ${ARGN} > /dev/full: expected exit 2 and one line 'cannot write to "
                        "standard output', got ${rc} and ${n} lines: ${e}")
  endif()
endfunction()

# dteach_absent(FILE... ): fail the test when any FILE exists (an output a failed run must not leave).
function(dteach_absent)
  foreach(f ${ARGN})
    if(EXISTS ${f})
      message(FATAL_ERROR "${f} exists, but the run that would have written it failed")
    endif()
  endforeach()
endfunction()
