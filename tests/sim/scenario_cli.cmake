# End-to-end: `dteach synth scenario` twice with one seed (bit-identical files), then
# `dteach recognize` with the paper's Table 2 on the output: 5 recognized, 2 pseudo double taps
# rejected as moving, the single tap rejected by timeout.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
set(scenario ${SRC}/datasets/scenarios/paper-section3c.yaml)
foreach(name a b)
  execute_process(COMMAND ${DTEACH} synth scenario ${scenario} --seed 7 -o ${OUT}/${name}.h5
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "synth scenario failed (${rc}): ${out}${err}")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT}/a.h5 ${OUT}/b.h5 RESULT_VARIABLE same)
if(NOT same EQUAL 0)
  message(FATAL_ERROR "same seed, different bytes: ${OUT}/a.h5 ${OUT}/b.h5")
endif()
execute_process(COMMAND ${DTEACH} synth scenario ${scenario} --seed 7 -o ${OUT}/a.h5
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(rc EQUAL 0 OR NOT err MATCHES "already exists; pass --force")
  message(FATAL_ERROR "an existing output must be refused without --force (${rc}): ${err}")
endif()
execute_process(COMMAND ${DTEACH} recognize ${OUT}/a.h5 --params ${SRC}/calibration/paper-dcra.yaml
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "recognize failed (${rc}): ${err}")
endif()
if(NOT out MATCHES "candidates: 8, recognized 5, moving 2, loaded 0, too_early 0, second_peak_too_small 0, timeout 1")
  message(FATAL_ERROR "unexpected recognizer outcome:\n${out}")
endif()
file(REMOVE_RECURSE ${OUT})
