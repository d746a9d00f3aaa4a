# End to end: `--realism none|panda|FILE` on every command that runs a simulated plant besides
# `synth dataset` (realism_cli.cmake): `synth scenario`, `teach` and closed-loop `replay`, where
# the option replaces the scenario's `realism:` key; the lookup of a relative FILE (working
# directory, then the shipped data); a missing FILE's one-line error; `replay --log` refusing it.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/cwd)
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

# sim_realism metadata of the first log of FILE into VAR ("" when absent).
function(realism_of file var)
  dteach_run(inspect ${file} --json -)
  string(JSON r ERROR_VARIABLE missing GET "${out}" 0 metadata sim_realism)
  if(missing)
    set(r "")
  endif()
  set(${var} "${r}" PARENT_SCOPE)
endfunction()

file(READ ${SRC}/datasets/scenarios/paper-section3c.yaml scenario)
file(WRITE ${OUT}/real-3c.yaml "${scenario}\nrealism: panda\n")
set(clean ${SRC}/datasets/scenarios/paper-section3c.yaml)
# The option over a scenario without the key, and over one with `realism: panda`.
dteach_run(synth scenario ${clean} --seed 1 --realism panda -o ${OUT}/opt.h5)
if(NOT out MATCHES "\nrealism: panda \\(--realism, replacing the scenario's realism: key\\)\n")
  message(FATAL_ERROR "synth scenario --realism panda does not name it:\n${out}")
endif()
realism_of(${OUT}/opt.h5 r)
if(NOT r MATCHES "^profile panda, ")
  message(FATAL_ERROR "synth scenario --realism panda: sim_realism '${r}'")
endif()
# The same profile by key or by option: the same bytes.
dteach_run(synth scenario ${OUT}/real-3c.yaml --seed 1 -o ${OUT}/key.h5)
dteach_run(synth scenario ${clean} --seed 1 -o ${OUT}/none.h5)
dteach_run(synth scenario ${OUT}/real-3c.yaml --seed 1 --realism none -o ${OUT}/key-none.h5)
realism_of(${OUT}/key-none.h5 r)
if(NOT r STREQUAL "")
  message(FATAL_ERROR "--realism none did not replace the key realism: panda ('${r}')")
endif()
dteach_different_samples(${OUT}/opt.h5 ${OUT}/none.h5 "--realism panda against the clean run")
dteach_different_samples(${OUT}/key.h5 ${OUT}/key-none.h5 "--realism none against the key's panda")

# A relative FILE: from a working directory without it, the shipped calibration/realism/panda.yaml
# (the built-in panda profile's source, name: panda) gives the built-in profile's samples, with a
# note on stderr; a file in the working directory is taken first.
execute_process(COMMAND ${DTEACH} synth scenario ${clean} --seed 1
                --realism calibration/realism/panda.yaml -o ${OUT}/shipped.h5
                WORKING_DIRECTORY ${OUT}/cwd RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
if(NOT rc EQUAL 0 OR NOT e MATCHES "--realism calibration/realism/panda.yaml: not in the working directory; using the shipped ")
  message(FATAL_ERROR "shipped --realism FILE: ${rc} ${e}")
endif()
realism_of(${OUT}/shipped.h5 shipped)
realism_of(${OUT}/opt.h5 builtin)
if(NOT shipped STREQUAL builtin)
  message(FATAL_ERROR "the shipped profile file draws '${shipped}', the built-in '${builtin}'")
endif()
file(MAKE_DIRECTORY ${OUT}/cwd/calibration/realism)
file(WRITE ${OUT}/cwd/calibration/realism/panda.yaml "realism:\n  name: local\n  sensor: {offset: [0.5, 0.5]}\n")
execute_process(COMMAND ${DTEACH} synth scenario ${clean} --seed 1
                --realism calibration/realism/panda.yaml -o ${OUT}/local.h5
                WORKING_DIRECTORY ${OUT}/cwd RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
realism_of(${OUT}/local.h5 r)
if(NOT rc EQUAL 0 OR NOT r MATCHES "^profile local, tau_ext offset")
  message(FATAL_ERROR "a profile in the working directory was not taken first: ${rc} '${r}' ${e}")
endif()

# A missing file: one line naming it, exit 2, no output.
dteach_refused("--realism 'nothere.yaml': no such file \\(looked up in the working directory, then in the shipped data; the built-in profiles are none and panda\\)"
               synth scenario ${clean} --seed 1 --realism nothere.yaml -o ${OUT}/missing.h5)
dteach_absent(${OUT}/missing.h5)

# A scenario whose realism: key names a missing file: refused as written; --realism replaces the
# key without its file being looked up (synth scenario and teach; replay loads the same way).
file(WRITE ${OUT}/gone-3c.yaml "${scenario}\nrealism: gone-profile.yaml\n")
dteach_refused("gone-profile.yaml" synth scenario ${OUT}/gone-3c.yaml --seed 1 -o ${OUT}/gone.h5)
dteach_absent(${OUT}/gone.h5)
dteach_run(synth scenario ${OUT}/gone-3c.yaml --seed 1 --realism none -o ${OUT}/gone-none.h5)
realism_of(${OUT}/gone-none.h5 r)
if(NOT r STREQUAL "")
  message(FATAL_ERROR "--realism none over a missing key file: sim_realism '${r}'")
endif()
dteach_run(synth scenario ${OUT}/gone-3c.yaml --seed 1 --realism panda -o ${OUT}/gone-panda.h5)
realism_of(${OUT}/gone-panda.h5 r)
if(NOT r MATCHES "^profile panda, ")
  message(FATAL_ERROR "--realism panda over a missing key file: sim_realism '${r}'")
endif()
file(READ ${SRC}/datasets/scenarios/teach-example.yaml teach_text)
file(WRITE ${OUT}/gone-teach.yaml "${teach_text}\nrealism: gone-profile.yaml\n")
dteach_refused("gone-profile.yaml" teach ${OUT}/gone-teach.yaml --quiet -o ${OUT}/gone-teach)
dteach_run(teach ${OUT}/gone-teach.yaml --realism none --quiet -o ${OUT}/gone-teach)

# teach and closed-loop replay simulate too: the option reaches their plant.
set(teach_sc ${SRC}/datasets/scenarios/teach-example.yaml)
dteach_run(teach ${teach_sc} --realism panda --quiet -o ${OUT}/teach)
if(NOT out MATCHES "\nrealism: panda \\(--realism")
  message(FATAL_ERROR "teach --realism panda does not name it:\n${out}")
endif()
realism_of(${OUT}/teach/log.h5 r)
if(NOT r MATCHES "^profile panda, ")
  message(FATAL_ERROR "teach --realism panda: sim_realism '${r}'")
endif()
dteach_run(replay ${OUT}/teach/trajectory.h5 --scenario ${teach_sc} --realism panda --quiet
           -o ${OUT}/replay)
realism_of(${OUT}/replay/log.h5 r)
if(NOT r MATCHES "^profile panda, ")
  message(FATAL_ERROR "replay --realism panda: sim_realism '${r}'")
endif()
dteach_refused("replay --log: --realism is for the closed loop"
               replay --log ${OUT}/teach/log.h5 --realism panda -o ${OUT}/audit)
dteach_absent(${OUT}/audit)
file(REMOVE_RECURSE ${OUT})
