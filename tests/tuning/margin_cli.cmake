# The CLI of issue #20's pieces: `dteach synth signals` generalization flags give the bytes of the
# same keys in a --config file, a bad range names its flag; `dteach tune --margin off` records
# itself in the command and leaves out the margin section, `--margin on` (the default) writes it;
# a bad --margin value is refused.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

file(WRITE ${OUT}/flags.yaml "events:\n  fast_double_tap: {per_minute: 1.5}\ntap:\n"
     "  second_ratio: [0.4, 1.1]\n  fast_interval: [0.06, 0.075]\n  resonance_hz: [25, 50]\n"
     "  damping_ratio: [0.03, 0.15]\n  resonance_per_log: true\n")
dteach_run(synth signals --seed 4 --logs 3 --duration 60 --config ${OUT}/flags.yaml -o ${OUT}/C.h5)
dteach_run(synth signals --seed 4 --logs 3 --duration 60 --second-ratio 0.4,1.1
           --fast-interval 0.06,0.075 --resonance-hz 25,50 --damping-ratio 0.03,0.15
           --fast-double-taps 1.5 --resonance-per-log -o ${OUT}/F.h5)
dteach_same_files(${OUT}/C.h5 ${OUT}/F.h5 "synth signals flags against the same keys in --config")
dteach_refused("--second-ratio: '0.4': expected LO,HI" synth signals --seed 4 -o ${OUT}/B.h5
               --second-ratio 0.4)
dteach_refused("tap.second_ratio = \\[1.1, 0.4\\]: lo must be <= hi" synth signals --seed 4
               -o ${OUT}/B.h5 --second-ratio 1.1,0.4)
dteach_absent(${OUT}/B.h5)

set(tune tune ${OUT}/F.h5 --prior ${SRC}/calibration/paper-dcra.yaml --fix t1,t2 --seed 1
    --starts 1)
dteach_run(${tune} -o ${OUT}/off.yaml --margin off)
file(READ ${OUT}/off.yaml off)
if(NOT off MATCHES "--margin off\"" OR off MATCHES "margin:")
  message(FATAL_ERROR "--margin off: expected the flag in the command and no margin section:\n${off}")
endif()
dteach_run(${tune} -o ${OUT}/on.yaml)
file(READ ${OUT}/on.yaml on)
if(NOT on MATCHES "# Safe margin: " OR NOT on MATCHES "\n  margin:\n    fraction: 0.75\n"
   OR on MATCHES "--margin")
  message(FATAL_ERROR "--margin on (default): expected the margin comment and section:\n${on}")
endif()
dteach_refused("tune --margin: 'maybe': expected on or off" ${tune} -o ${OUT}/bad.yaml
               --margin maybe)
dteach_absent(${OUT}/bad.yaml)
