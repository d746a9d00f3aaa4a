# The README's generalization lines end to end: 8 logs of the generalization profile, tuned in
# decay mode, scored on the held-out set, which must show #20's target: no false activation
# (--max-fp-per-hour 0 exits 1 otherwise) and F1 >= 0.98.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

dteach_run(synth signals --config ${SRC}/datasets/signals-generalization.yaml --seed 1 --logs 8
           -o ${OUT}/train8.h5)
dteach_run(tune ${OUT}/train8.h5 --prior ${SRC}/calibration/paper-dcra.yaml --fix t1,t2 --seed 1
           --c2-mode decay -o ${OUT}/decay.yaml)
dteach_run(score ${SRC}/datasets/signals-heldout/ --params ${OUT}/decay.yaml --max-fp-per-hour 0
           --json ${OUT}/score.json)
file(READ ${OUT}/score.json json)
string(JSON f1 GET "${json}" total f1)
string(JSON fp GET "${json}" total fp)
if(NOT fp EQUAL 0 OR f1 LESS 0.98)
  message(FATAL_ERROR "held-out after the 8-log decay tune: FP ${fp}, F1 ${f1} (want 0 and >= 0.98)")
endif()
message(STATUS "held-out: FP ${fp}, F1 ${f1}")
