# `--progress` on tune and score: a bar on stderr whose last state is 100% of the job's units,
# and the same stdout and output files as the run without it (the bar is never an output).
# (synth dataset's bar: tests/sim/dataset_cli.cmake.)
# Inputs: -DDTEACH=<dteach binary> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/plain ${OUT}/bar)
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
dteach_run(synth signals --seed 3 --logs 4 --duration 60 -o ${OUT}/s.h5)

# dteach_pair(NAME ARGS...): runs `dteach ARGS...` in OUT/plain and `dteach ARGS... --progress` in
# OUT/bar (the same relative output names, so the files may be compared byte for byte); sets
# NAME_out / NAME_err (plain) and NAME_bar_out / NAME_bar_err (with --progress).
function(dteach_pair name)
  foreach(mode plain bar)
    set(extra "")
    if(mode STREQUAL "bar")
      set(extra --progress)
    endif()
    execute_process(COMMAND ${DTEACH} ${ARGN} ${extra} WORKING_DIRECTORY ${OUT}/${mode}
                    RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "dteach ${ARGN} ${extra} failed (${rc}): ${o}${e}")
    endif()
    set(suffix "")
    if(mode STREQUAL "bar")
      set(suffix _bar)
    endif()
    set(${name}${suffix}_out "${o}" PARENT_SCOPE)
    set(${name}${suffix}_err "${e}" PARENT_SCOPE)
  endforeach()
endfunction()

# expect_bar(WHAT ERR UNITS): without a terminal the plain run's stderr is empty (checked by the
# caller); ERR, the --progress run's stderr, is nothing but the bar: states separated by '\r',
# the first at 0, the last at 100% of UNITS ("4/4 solves") and ending the line.
function(expect_bar what err units)
  if(NOT err MATCHES "^\r\\[ +\\]   0% 0/")
    message(FATAL_ERROR "${what} --progress: the bar does not start at 0%:\n${err}")
  endif()
  if(NOT err MATCHES "\r\\[=+\\] 100% ${units}, [0-9]+ s *\n$")
    message(FATAL_ERROR "${what} --progress: the bar does not end at 100% ${units}:\n${err}")
  endif()
  string(REGEX REPLACE "\r\\[[= ]+\\] +[0-9]+% [0-9]+/[0-9]+ [a-z]+, [0-9]+ s(, ETA [-0-9a-z ]+)? *"
                       "" rest "${err}")
  if(NOT rest STREQUAL "\n")
    message(FATAL_ERROR "${what} --progress: stderr holds more than the bar: '${rest}'")
  endif()
endfunction()

# --- tune: 1 start x 4 temperatures = 4 solves -------------------------------------------------
dteach_pair(tune tune ${OUT}/s.h5 -o t.yaml --json t.json --starts 1)
expect_bar("tune" "${tune_bar_err}" "4/4 solves")
if(NOT tune_err STREQUAL "")
  message(FATAL_ERROR "tune without --progress wrote to stderr (no terminal): ${tune_err}")
endif()
# The report's wall time (twice) is the one thing that differs between any two runs.
foreach(v tune_out tune_bar_out)
  string(REGEX REPLACE "wall time [0-9.]+ s" "wall time X s" ${v} "${${v}}")
  string(REGEX REPLACE "exact evaluations, [0-9.]+ s" "exact evaluations, X s" ${v} "${${v}}")
endforeach()
if(NOT tune_out STREQUAL tune_bar_out)
  message(FATAL_ERROR "tune: stdout differs with --progress:\n${tune_out}\n---\n${tune_bar_out}")
endif()
dteach_same_files(${OUT}/plain/t.yaml ${OUT}/bar/t.yaml "tune --progress changed the calibration")
dteach_same_files(${OUT}/plain/t.json ${OUT}/bar/t.json "tune --progress changed the JSON report")

# --- score: 4 logs; with --keep-going the unit is the file -------------------------------------
dteach_pair(score score ${OUT}/s.h5 --json sc.json)
expect_bar("score" "${score_bar_err}" "4/4 logs")
if(NOT score_err STREQUAL "" OR NOT score_out STREQUAL score_bar_out)
  message(FATAL_ERROR "score: stderr without --progress '${score_err}', or stdout differs with it:"
                      "\n${score_out}\n---\n${score_bar_out}")
endif()
dteach_same_files(${OUT}/plain/sc.json ${OUT}/bar/sc.json "score --progress changed the JSON")

dteach_pair(keep score ${OUT}/s.h5 --keep-going)
expect_bar("score --keep-going" "${keep_bar_err}" "1/1 files")
if(NOT keep_out STREQUAL keep_bar_out)
  message(FATAL_ERROR "score --keep-going: stdout differs with --progress")
endif()
