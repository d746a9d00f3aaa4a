# End-to-end: `dteach synth scenario` twice with one seed (bit-identical files), then
# `dteach recognize` with the paper's Table 2 on the output: 5 recognized, 2 pseudo double taps
# rejected as moving, the single tap rejected by timeout. Then the robot-model options
# (--calibration, --urdf): another model gives another log, reproducibly, names itself in the
# log's sim_model metadata, is the model the log was simulated with (gravity torques at rest
# against `dteach estimate`'s from the same file), and a bad file is one line, exit 2, no output.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
set(scenario ${SRC}/datasets/scenarios/paper-section3c.yaml)
foreach(name a b)
  execute_process(COMMAND ${DTEACH} synth scenario ${scenario} --seed 7 -o ${OUT}/${name}.h5
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "synth scenario failed (${rc}): ${out}${err}")
  endif()
endforeach()
dteach_same_files(${OUT}/a.h5 ${OUT}/b.h5 "same seed, different bytes")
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

# --- Robot model options ---------------------------------------------------------------------
set(pert ${SRC}/calibration/panda-perturbed.yaml)
set(urdf ${SRC}/calibration/panda.urdf)
# metadata(FILE VAR): the sim_model metadata of FILE's first log ("" when absent).
function(metadata file var)
  dteach_run(inspect ${file} --json -)
  string(JSON v ERROR_VARIABLE missing GET "${out}" 0 metadata sim_model)
  if(missing)
    set(v "")
  endif()
  set(${var} "${v}" PARENT_SCOPE)
endfunction()
# (a) The perturbed calibration (link masses and inertias x 0.7-1.3, K x 0.7, D x 1.5, B x 1.3,
# friction x 2): the same bytes twice, not the default's bytes, and the file named in the log.
foreach(name p1 p2)
  dteach_run(synth scenario ${scenario} --seed 7 --calibration ${pert} -o ${OUT}/${name}.h5)
endforeach()
string(FIND "${out}" "robot model: ${pert} on the built-in calibration/panda.urdf; deliberately perturbed" at)
if(at EQUAL -1)
  message(FATAL_ERROR "synth scenario --calibration does not name the model:\n${out}")
endif()
dteach_same_files(${OUT}/p1.h5 ${OUT}/p2.h5 "--calibration: same seed, different bytes")
dteach_different_samples(${OUT}/a.h5 ${OUT}/p1.h5 "--calibration ${pert} gave the default model's bytes")
metadata(${OUT}/p1.h5 model)
string(FIND "${model}" "${pert} on the built-in calibration/panda.urdf; deliberately perturbed" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "the log does not record the calibration: sim_model = '${model}'")
endif()
metadata(${OUT}/a.h5 model)
if(NOT model STREQUAL "")
  message(FATAL_ERROR "a default-model log must not carry sim_model (it was '${model}')")
endif()
dteach_run(synth scenario ${scenario} --seed 7 --urdf ${urdf} --calibration ${pert} -o ${OUT}/u.h5)
metadata(${OUT}/u.h5 model)
string(FIND "${model}" "${pert} on ${urdf} (panda_link0 -> panda_link8); deliberately" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "--urdf: the log does not record URDF and calibration: sim_model = '${model}'")
endif()

# (b) The log was simulated with the model the flag named. A still arm (no contact, no sensor
# noise) at rest has tau_J = g(q) of the simulated model. `dteach estimate --method static` computes
# g(q) - tau_J with KDL from a calibration file (an implementation independent of the simulator's
# recursive dynamics): with the same file the residual must be round-off (< 1e-6 Nm; measured
# ~1e-13), with the embedded Panda it is the perturbed link masses' gravity, 0.47 Nm on joint 4
# (must exceed 0.1 Nm on some joint). And the other way round on a default-model log.
# The estimate keeps its friction term: tau_J carries the link-side friction (docs/model.md,
# "Friction"), ~0 on a still arm. The perturbed file's doubled friction (phi1, phi2 x 2: a slope
# of 5.8 Nm s/rad at rest on joint 7 against its kd of 0.77) is not held still by the position
# loop with the full link-friction compensation (joint 7 wanders at up to 0.14 rad/s), so the
# still arm takes the perturbed file with the shipped friction: its links and B, K, D perturbed.
file(WRITE ${OUT}/still.yaml "name: still\nduration_s: 1\nnoise: {torque_scale: 0}\ntimeline:\n  - {at: 0, mode: position}\n")
file(READ ${pert} still_text)
file(READ ${SRC}/calibration/panda.yaml shipped)
string(REGEX MATCHALL "phi[123]: [-0-9.e]+" from "${still_text}")
string(REGEX MATCHALL "phi[123]: [-0-9.e]+" to "${shipped}")
foreach(a b IN ZIP_LISTS from to)
  string(REPLACE "${a}  #" "${b}  #" still_text "${still_text}")
endforeach()
file(WRITE ${OUT}/pert_still.yaml "${still_text}")
set(pert_still ${OUT}/pert_still.yaml)
dteach_run(synth scenario ${OUT}/still.yaml --seed 1 --calibration ${pert_still} -o ${OUT}/still_pert.h5)
dteach_run(synth scenario ${OUT}/still.yaml --seed 1 -o ${OUT}/still_panda.h5)
# residual(LOG MODEL EXPECT): EXPECT "zero" (every joint within 1e-6 Nm) or "nonzero" (some joint
# beyond 0.1 Nm) for the static estimate of LOG with MODEL (perturbed: the file; builtin: the
# embedded Panda).
function(residual log model expect)
  set(args)
  if(model STREQUAL "perturbed")
    set(args --urdf ${urdf} --calibration ${pert_still})
  endif()
  dteach_run(estimate ${OUT}/${log}.h5 --method static ${args} -o ${OUT}/est_${log}_${model}.h5)
  dteach_run(inspect ${OUT}/est_${log}_${model}.h5 --json -)
  set(small TRUE)
  set(large FALSE)
  foreach(j RANGE 6)
    string(JSON lo GET "${out}" 0 ranges tau_ext ${j} min)
    string(JSON hi GET "${out}" 0 ranges tau_ext ${j} max)
    if(lo LESS -1e-6 OR hi GREATER 1e-6)
      set(small FALSE)
    endif()
    if(hi LESS -0.1 OR lo GREATER 0.1)
      set(large TRUE)
    endif()
  endforeach()
  if((expect STREQUAL "zero" AND NOT small) OR (expect STREQUAL "nonzero" AND NOT large))
    message(FATAL_ERROR "static residual of ${log} with the ${model} model: expected ${expect}:\n${out}")
  endif()
endfunction()
residual(still_pert perturbed zero)
residual(still_pert builtin nonzero)
residual(still_panda builtin zero)
residual(still_panda perturbed nonzero)

# (c) Bad model files: one line naming the file and the key, exit 2, no output.
file(READ ${pert} text)
string(REPLACE "stiffness: 7000.0" "stiffness: -5" bad_k "${text}")
file(WRITE ${OUT}/bad_k.yaml "${bad_k}")
string(REPLACE "name: panda_joint3" "name: panda_jointX" bad_joint "${text}")
file(WRITE ${OUT}/bad_joint.yaml "${bad_joint}")
string(REPLACE "stiffness: 7000.0" "stifness: 7000.0" bad_key "${text}")
file(WRITE ${OUT}/bad_key.yaml "${bad_key}")
file(WRITE ${OUT}/bad.urdf "<robot name=\"x\"><link name=\"a\"/>\n")
set(run synth scenario ${OUT}/still.yaml --seed 1 -o ${OUT}/bad.h5)
dteach_refused("file '${OUT}/bad_k.yaml': calibration joint 1 'panda_joint1' stiffness = -5: must be a finite number > 0"
               ${run} --calibration ${OUT}/bad_k.yaml)
dteach_refused("file '${OUT}/bad_key.yaml', line [0-9]+, column [0-9]+: model.joints\\[1\\].stifness: unknown key"
               ${run} --calibration ${OUT}/bad_key.yaml)
dteach_refused("file '${OUT}/bad_joint.yaml': calibration joint 3 is 'panda_jointX' but movable joint 3 of the chain of this model is 'panda_joint3'"
               ${run} --calibration ${OUT}/bad_joint.yaml)
dteach_refused("file '${SRC}/calibration/paper-dcra.yaml', line [0-9]+, column [0-9]+: expected a top-level 'model:' map"
               ${run} --calibration ${SRC}/calibration/paper-dcra.yaml)
dteach_refused("file '${OUT}/bad.urdf': not a valid URDF"
               ${run} --urdf ${OUT}/bad.urdf --calibration ${pert})
dteach_refused("file '${urdf}': tip link 'nolink' not found"
               ${run} --urdf ${urdf} --calibration ${pert} --tip-link nolink)
dteach_refused("--calibration: File does not exist: ${OUT}/missing.yaml"
               ${run} --calibration ${OUT}/missing.yaml)
dteach_refused("--urdf requires --calibration" ${run} --urdf ${urdf})
dteach_refused("--tip-link requires --urdf" ${run} --calibration ${pert} --tip-link panda_link7)
if(EXISTS ${OUT}/bad.h5)
  message(FATAL_ERROR "a refused model left an output behind")
endif()
file(GLOB leftovers ${OUT}/*tmp*)
if(leftovers)
  message(FATAL_ERROR "temporaries left behind: ${leftovers}")
endif()
file(REMOVE_RECURSE ${OUT})
