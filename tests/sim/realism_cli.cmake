# End to end: the README's realistic dataset lines (`synth dataset --realism panda`, then scoring
# it with the clean-data calibration without and with offset removal), thread independence of a
# realistic dataset, a realism profile file, the scenario key `realism:`, and refusals.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
set(tuned ${SRC}/calibration/tuned.yaml)

# "TP n" of a `dteach score` run.
function(true_positives var)
  dteach_run(score ${ARGN})
  if(NOT out MATCHES "\nscore: [0-9]+ logs, [^\n]*: TP ([0-9]+) FP ([0-9]+) FN ([0-9]+)")
    message(FATAL_ERROR "no score line in: ${out}")
  endif()
  set(${var} ${CMAKE_MATCH_1} PARENT_SCOPE)
endfunction()

# The README lines (datasets/README.md explains the numbers), and the clean dataset of the same
# seed: same events and taps, so the same double taps to find.
set(common synth dataset --count 4 --seed 1 --double-tap-weight 8)
dteach_run(${common} --realism panda -o ${OUT}/real.h5)
if(NOT out MATCHES "realism: panda \\(each log's plant")
  message(FATAL_ERROR "synth dataset --realism panda does not name the profile:\n${out}")
endif()
dteach_run(${common} -o ${OUT}/clean.h5)
true_positives(clean ${OUT}/clean.h5 --params ${tuned})
true_positives(raw ${OUT}/real.h5 --params ${tuned})
true_positives(fixed ${OUT}/real.h5 --params ${tuned} --zero-offset standstill)
message(STATUS "tuned.yaml: clean ${clean} TP, realistic ${raw} TP, with --zero-offset standstill ${fixed} TP")
# README.md quotes these figures ("TP 0", "TP 17 of 18"): update it with them.
if(NOT clean EQUAL 17 OR NOT raw EQUAL 0 OR NOT fixed EQUAL clean)
  message(FATAL_ERROR "offsets must break the clean calibration and offset removal restore it: "
                      "clean ${clean}, realistic ${raw}, realistic with standstill removal ${fixed}")
endif()
dteach_run(inspect ${OUT}/real.h5 --json -)
string(JSON realism GET "${out}" 0 metadata sim_realism)
if(NOT realism MATCHES "^profile panda, .*tau_ext offset \\[")
  message(FATAL_ERROR "log 0 does not record its realism draw: '${realism}'")
endif()
dteach_run(inspect ${OUT}/clean.h5 --json -)
string(JSON realism ERROR_VARIABLE missing GET "${out}" 0 metadata sim_realism)
if(NOT missing)
  message(FATAL_ERROR "a clean dataset must not carry sim_realism (it was '${realism}')")
endif()

# Same seed, any thread count: the same bytes.
dteach_run(${common} --duration 6 --realism panda --threads 1 -o ${OUT}/t1.h5)
dteach_run(${common} --duration 6 --realism panda --threads 3 -o ${OUT}/t3.h5)
dteach_same_files(${OUT}/t1.h5 ${OUT}/t3.h5 "--realism panda: 1 and 3 threads gave different files")
dteach_different_samples(${OUT}/t1.h5 ${OUT}/real.h5 "a 6 s and a 20 s dataset")

# A profile file (offsets only) and its errors.
file(WRITE ${OUT}/offsets.yaml "realism:\n  name: offsets only\n  sensor: {offset: [0.5, 0.5]}\n")
dteach_run(${common} --duration 6 --realism ${OUT}/offsets.yaml -o ${OUT}/f.h5)
dteach_run(inspect ${OUT}/f.h5 --json -)
string(JSON realism GET "${out}" 0 metadata sim_realism)
if(NOT realism MATCHES "^profile offsets only, tau_ext offset \\[-?0.500, ")
  message(FATAL_ERROR "the profile file's offsets are not what the log records: '${realism}'")
endif()
file(WRITE ${OUT}/bad.yaml "realism:\n  sensor: {offest: 0.5}\n")
dteach_refused("realism.sensor.offest: unknown key" ${common} --realism ${OUT}/bad.yaml -o ${OUT}/b.h5)
dteach_refused("--realism .[^ ]*missing.yaml.: no such file \\(looked up in the working directory, then in the shipped data" ${common} --realism ${OUT}/missing.yaml -o ${OUT}/b.h5)
dteach_absent(${OUT}/b.h5)

# The scenario key.
file(READ ${SRC}/datasets/scenarios/paper-section3c.yaml scenario)
file(WRITE ${OUT}/real-3c.yaml "${scenario}\nrealism: panda\n")
dteach_run(synth scenario ${OUT}/real-3c.yaml --seed 1 -o ${OUT}/sc.h5)
dteach_run(inspect ${OUT}/sc.h5 --json -)
string(JSON realism GET "${out}" 0 metadata sim_realism)
if(NOT realism MATCHES "^profile panda, ")
  message(FATAL_ERROR "synth scenario with realism: panda does not record it: '${realism}'")
endif()
# The key's profile file is an input of the run: -o cannot replace it, not even with --force (a
# symlink named like a log output is still the profile).
file(WRITE ${OUT}/file-3c.yaml "${scenario}\nrealism: offsets.yaml\n")
file(CREATE_LINK ${OUT}/offsets.yaml ${OUT}/offsets-link.h5 SYMBOLIC)
dteach_refused("offsets-link\\.h5.*refusing to overwrite an input" synth scenario ${OUT}/file-3c.yaml
               --seed 1 -o ${OUT}/offsets-link.h5 --force)
dteach_run(synth scenario ${OUT}/file-3c.yaml --seed 1 -o ${OUT}/sc3.h5)
file(READ ${OUT}/offsets.yaml profile_after)
if(NOT profile_after MATCHES "^realism:\n  name: offsets only")
  message(FATAL_ERROR "the realism profile file was replaced: ${profile_after}")
endif()
file(WRITE ${OUT}/bad-3c.yaml "${scenario}\nrealism: nothere.yaml\n")
dteach_refused("nothere.yaml" synth scenario ${OUT}/bad-3c.yaml --seed 1 -o ${OUT}/sc2.h5)
dteach_absent(${OUT}/sc2.h5)
file(REMOVE_RECURSE ${OUT})
