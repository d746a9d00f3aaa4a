# `dteach tune --c2-mode decay` end to end: tau_r derived from the embedded Panda's transmission
# (2 B / D of joints 1-4 = 0.6 / 7.7 s) or given, the floor a_min tuned within (0, a], the
# calibration read back by the scorer and written with the decay keys; the refusals.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

dteach_run(synth signals --seed 3 --logs 3 --duration 40 -o ${OUT}/X.h5)
set(tune tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml --seed 1 --starts 1
    --fix t1,t2 --c2-mode decay)
dteach_run(${tune} -o ${OUT}/D.yaml)
file(READ ${OUT}/D.yaml yaml)
# format_shortest(0.6 / 7.7) = 0.07792207792207792
if(NOT yaml MATCHES "\n  c2_mode: decay  #" OR NOT yaml MATCHES "\n  tau_r: 0\\.0779220779220779[0-9]*  #")
  message(FATAL_ERROR "no decay keys with the Panda's tau_r in:\n${yaml}")
endif()
string(REGEX MATCH "\n  a: ([0-9.e-]+)" _ "${yaml}")
set(a ${CMAKE_MATCH_1})
string(REGEX MATCH "\n  a_min: ([0-9.e-]+)" _ "${yaml}")
set(a_min ${CMAKE_MATCH_1})
if(a_min STREQUAL "" OR a_min GREATER a)
  message(FATAL_ERROR "a_min = '${a_min}' must be in (0, a = ${a}]")
endif()
if(NOT yaml MATCHES "--c2-mode decay")
  message(FATAL_ERROR "the command line does not record --c2-mode:\n${yaml}")
endif()
dteach_run(score ${OUT}/X.h5 --params ${OUT}/D.yaml)
dteach_run(${tune} --tau-r 0.05 -o ${OUT}/D2.yaml)
file(READ ${OUT}/D2.yaml yaml2)
if(NOT yaml2 MATCHES "\n  tau_r: 0\\.05  #")
  message(FATAL_ERROR "--tau-r 0.05 not used:\n${yaml2}")
endif()
dteach_refused("only with --c2-mode decay" tune ${OUT}/X.h5 -o ${OUT}/bad.yaml --tau-r 0.05)
foreach(v -1 0 abc 1e400 0.05x)
  dteach_refused("--tau-r: '${v}' is not a positive number \\(run with" tune ${OUT}/X.h5 -o ${OUT}/bad.yaml
                 --c2-mode decay --tau-r ${v})
endforeach()
dteach_refused("--tau-r: an empty value is not a number" tune ${OUT}/X.h5 -o ${OUT}/bad.yaml
               --c2-mode decay --tau-r=)
# --transmission only computes tau_r: with --tau-r it would be ignored.
dteach_refused("tune --tau-r and --transmission: give one" tune ${OUT}/X.h5 -o ${OUT}/bad.yaml
               --c2-mode decay --tau-r 0.05 --transmission ${SRC}/calibration/panda.yaml)
dteach_refused("--c2-mode: decaying not in" tune ${OUT}/X.h5 -o ${OUT}/bad.yaml --c2-mode decaying)
