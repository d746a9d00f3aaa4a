# `dteach tune` with dip and s tuned (--tune-window on, the default) end to end: dip and s tuned within their bounds and shown in the
# calibration, the report and the --json report; --fix dip,s holds them at the prior; the
# refusals of bad bounds (one line naming the option and the rule).
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

dteach_run(synth signals --seed 3 --logs 3 --duration 40 -o ${OUT}/X.h5)
set(base tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml --seed 1 --starts 1)
set(tune ${base} --fix t1,t2)
dteach_run(${tune} --tune-window on --dip-range 0.4,1 --s-range 0.06,0.15 -o ${OUT}/W.yaml
           --json ${OUT}/W.json)
if(NOT out MATCHES "\nprior: [^\n]*, s 0\\.1 s, dip 1\n" OR NOT out MATCHES "\ntuned: [^\n]*, s [0-9.]+ s, dip [0-9.]+\n"
   OR NOT out MATCHES "\ndip and s \\(exact grid search, s in \\[0\\.06, 0\\.15\\] s, dip in \\[0\\.4, 1\\]")
  message(FATAL_ERROR "no dip and s in the report:\n${out}")
endif()
file(READ ${OUT}/W.yaml yaml)
file(READ ${OUT}/W.json json)
string(JSON s GET "${json}" tuned s)
string(JSON dip GET "${json}" tuned dip)
if(s LESS 0.06 OR s GREATER 0.15 OR dip LESS 0.4 OR dip GREATER 1)
  message(FATAL_ERROR "tuned s = ${s}, dip = ${dip} outside --s-range 0.06,0.15 / --dip-range 0.4,1")
endif()
string(REGEX MATCH "\n  s: ([0-9.e-]+)" _ "${yaml}")
if(NOT CMAKE_MATCH_1 EQUAL s)
  message(FATAL_ERROR "calibration s '${CMAKE_MATCH_1}' differs from the report's ${s}")
endif()
if(NOT yaml MATCHES " --seed 1 --fa-weight 3 --starts 1 --dip-range 0.4,1 --s-range 0.06,0.15\""
   OR NOT yaml MATCHES "tune_window: true, dip_range: \\[0\\.4, 1\\], dip_step: 0\\.05, s_range: \\[0\\.06, 0\\.15\\]"
   OR NOT yaml MATCHES "\n  window:\n    exact_evaluations: [0-9]+\n")
  message(FATAL_ERROR "the calibration does not record the window options:\n${yaml}")
endif()
string(JSON window_evals GET "${json}" window exact_evaluations)
if(window_evals LESS 1)
  message(FATAL_ERROR "no window evaluations in the JSON report")
endif()
dteach_run(score ${OUT}/X.h5 --params ${OUT}/W.yaml)
# --tune-window off: the tuner without the stage; the command records the switch.
dteach_run(${tune} --tune-window off -o ${OUT}/O.yaml --json ${OUT}/O.json)
file(READ ${OUT}/O.yaml oyaml)
file(READ ${OUT}/O.json ojson)
if(oyaml MATCHES "tune_window: true" OR oyaml MATCHES "\n  window:" OR ojson MATCHES "\"window\""
   OR NOT oyaml MATCHES "--starts 1 --tune-window off\"")
  message(FATAL_ERROR "--tune-window off still shows the stage:\n${oyaml}")
endif()
# Held at the prior: the calibration keeps the prior's s = 0.1 and dip = 1.
dteach_run(${base} --fix t1,t2,dip,s -o ${OUT}/H.yaml --json ${OUT}/H.json)
file(READ ${OUT}/H.json hjson)
string(JSON hs GET "${hjson}" tuned s)
string(JSON hdip GET "${hjson}" tuned dip)
if(NOT hs EQUAL 0.1 OR NOT hdip EQUAL 1)
  message(FATAL_ERROR "--fix dip,s moved them: s = ${hs}, dip = ${hdip}")
endif()

dteach_refused("tune option dip_range.hi = 1.5: must be <= 1 \\(dip is in \\(0, 1\\]\\)"
               ${tune} --tune-window on --dip-range 0.3,1.5 -o ${OUT}/bad.yaml)
dteach_refused("tune option s_range = \\[0.2, 0.05\\]: must be finite with 0 < lo < hi"
               ${tune} --tune-window on --s-range 0.2,0.05 -o ${OUT}/bad.yaml)
dteach_refused("tune --s-range: '0.1': expected LO,HI \\(two finite numbers, e.g. 0.3,1\\)"
               ${tune} --tune-window on --s-range 0.1 -o ${OUT}/bad.yaml)
dteach_refused("tune --dip-range / --s-range: only with --tune-window on"
               ${tune} --tune-window off --dip-range 0.5,1 -o ${OUT}/bad.yaml)
dteach_refused("tune --tune-window: 'yes': expected on or off"
               ${tune} --tune-window yes -o ${OUT}/bad.yaml)
dteach_refused("tune option s \\(fixed\\) = 0.5: must be in s_range = \\[0.05, 0.2\\]"
               ${base} --fix s=0.5 -o ${OUT}/bad.yaml)
# --fix a_min: accepted; with c2_mode decay the report's lines carry a_min.
dteach_run(${base} --fix t1,t2,a_min --c2-mode decay -o ${OUT}/A.yaml)
if(NOT out MATCHES "\nprior: c1 [^\n]*, a_min [0-9.]+, t1" OR NOT out MATCHES "\ntuned: c1 [^\n]*, a_min [0-9.]+, t1")
  message(FATAL_ERROR "no a_min in the report's prior/tuned lines:\n${out}")
endif()
foreach(f bad.yaml)
  if(EXISTS ${OUT}/${f})
    message(FATAL_ERROR "a refused run wrote ${f}")
  endif()
endforeach()
