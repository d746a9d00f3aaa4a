# The installed dteach on its own: install into a scratch prefix, move the prefix (the binary
# must find share/dteach relative to itself, not where it was installed), then run it from a
# working directory outside the source tree with shipped files named as in the README
# (`calibration/...`, `datasets/scenarios/...`) and with its built-in default calibration. Its
# outputs must be byte-identical to the build tree's given the source files by absolute path.
# Also: the build-tree binary falls back to the source tree for the same names.
# Inputs: -DBUILD=<build dir> -DDTEACH=<build-tree dteach> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/elsewhere ${OUT}/reference)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${OUT}/staged
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}): ${err}")
endif()
file(RENAME ${OUT}/staged ${OUT}/moved)
set(prefix ${OUT}/moved)
set(share ${prefix}/share/dteach)
set(installed ${prefix}/bin/dteach)
# The directories as regular expressions (a build path may hold '+' or '.').
string(REGEX REPLACE "([][+.*()^$?|\\])" "\\\\\\1" share_re "${share}")
string(REGEX REPLACE "([][+.*()^$?|\\])" "\\\\\\1" src_re "${SRC}")

# Every shipped file is installed, with the same bytes.
file(GLOB_RECURSE shipped RELATIVE ${SRC} ${SRC}/calibration/* ${SRC}/datasets/scenarios/*)
list(LENGTH shipped n)
if(n LESS 10)
  message(FATAL_ERROR "only ${n} shipped files found under ${SRC}: the check would test nothing")
endif()
foreach(f ${shipped})
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${SRC}/${f} ${share}/${f}
                  RESULT_VARIABLE differ)
  if(NOT differ EQUAL 0)
    message(FATAL_ERROR "${share}/${f} is missing or differs from ${SRC}/${f}")
  endif()
endforeach()

# run(DIR EXE ARGS...): `EXE ARGS...` in DIR, exit 0 required; sets `out` and `err`.
function(run dir exe)
  execute_process(COMMAND ${exe} ${ARGN} WORKING_DIRECTORY ${dir}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${exe} ${ARGN} (in ${dir}) failed (${rc}): ${o}${e}")
  endif()
  set(out "${o}" PARENT_SCOPE)
  set(err "${e}" PARENT_SCOPE)
endfunction()
# same(A B WHAT): files A and B exist and are byte-identical.
function(same a b what)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${a} ${b} RESULT_VARIABLE differ)
  if(NOT differ EQUAL 0)
    message(FATAL_ERROR "${what}: ${a} and ${b} differ (or one is missing)")
  endif()
endfunction()

# A shipped scenario by its relative name, on the built-in default model: the note names the
# installed file (not the source tree's), and the log is the reference run's.
set(scn datasets/scenarios/paper-section3c.yaml)
run(${OUT}/elsewhere ${installed} synth scenario ${scn} --seed 1 -o sc.h5)
if(NOT err MATCHES "using the shipped ${share_re}/${scn}\n$")
  message(FATAL_ERROR "the installed dteach did not take ${scn} from ${share}: '${err}'")
endif()
set(scn_out "${out}")
run(${OUT}/reference ${DTEACH} synth scenario ${SRC}/${scn} --seed 1 -o sc.h5)
same(${OUT}/elsewhere/sc.h5 ${OUT}/reference/sc.h5 "synth scenario, installed vs build tree")
string(REGEX REPLACE "wall time [^\n]*" "" scn_out "${scn_out}")
string(REGEX REPLACE "wall time [^\n]*" "" out "${out}")
if(NOT scn_out STREQUAL out)
  message(FATAL_ERROR "synth scenario reports differ:\n${scn_out}\n---\n${out}")
endif()

# A shipped calibration by its relative name: the same score as with the source file.
run(${OUT}/elsewhere ${installed} score sc.h5 --params calibration/paper-dcra.yaml --json s.json)
if(NOT err MATCHES "using the shipped ${share_re}/calibration/paper-dcra\\.yaml\n$")
  message(FATAL_ERROR "the installed dteach did not take the calibration from ${share}: '${err}'")
endif()
set(score_out "${out}")
run(${OUT}/reference ${DTEACH} score sc.h5 --params ${SRC}/calibration/paper-dcra.yaml --json s.json)
if(NOT score_out STREQUAL out)
  message(FATAL_ERROR "score reports differ:\n${score_out}\n---\n${out}")
endif()
same(${OUT}/elsewhere/s.json ${OUT}/reference/s.json "score --json, installed vs build tree")

# The built-in default calibration (panda-sim.yaml, compiled in) of a closed-loop session.
run(${OUT}/elsewhere ${installed} teach datasets/scenarios/teach-example.yaml -o teach --quiet)
run(${OUT}/reference ${DTEACH} teach ${SRC}/datasets/scenarios/teach-example.yaml -o teach --quiet)
foreach(f log.h5 timeline.csv trajectory.h5)
  same(${OUT}/elsewhere/teach/${f} ${OUT}/reference/teach/${f} "teach ${f}, installed vs build tree")
endforeach()

# A name that is neither here nor shipped stays an error naming what was given.
execute_process(COMMAND ${installed} score sc.h5 --params calibration/no-such.yaml
                WORKING_DIRECTORY ${OUT}/elsewhere RESULT_VARIABLE rc ERROR_VARIABLE err OUTPUT_QUIET)
if(NOT rc EQUAL 2 OR NOT err MATCHES "^dteach: error: .*calibration/no-such.yaml")
  message(FATAL_ERROR "a missing calibration: expected exit 2 naming it, got ${rc}: ${err}")
endif()

# From the build tree, the same names fall back to the source tree.
run(${OUT}/elsewhere ${DTEACH} score sc.h5 --params calibration/paper-dcra.yaml)
if(NOT err MATCHES "using the shipped ${src_re}/calibration/paper-dcra\\.yaml\n$" OR NOT out STREQUAL score_out)
  message(FATAL_ERROR "the build-tree dteach did not fall back to ${SRC}: '${err}'")
endif()
