# End-to-end: `dteach synth excitation` (training with taps, held-out without), `dteach identify`
# from the deliberately perturbed calibration/panda-perturbed.yaml with --holdout and --json, then
# `dteach estimate` with the identified calibration; `--json -` and the kept recognizer: section of
# the initial file; the README's workflow for one's own robot
# (identify -> synth dataset --calibration -> tune -> teach), with the identified model being the
# one simulated; and the refusals (bad --what, existing output).
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
dteach_run(synth excitation --seed 1 --duration 20 --taps 3 -o ${OUT}/train.h5)
dteach_run(synth excitation --seed 2 --duration 10 --taps 0 -o ${OUT}/hold.h5)
dteach_run(identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml -o ${OUT}/ident.yaml
    --what inertial,friction,elasticity --holdout ${OUT}/hold.h5 --json ${OUT}/report.json)
if(NOT out MATCHES "identify: converged" OR NOT out MATCHES "recognizer a = 0.990: safe")
  message(FATAL_ERROR "unexpected identify output:\n${out}")
endif()
# The held-out residual drops from the perturbed model's tenths of a Nm to the sensor noise's
# few thousandths (filtered 0.03 Nm noise at 15 Hz of 1 kHz: 0.03 sqrt(0.03) ~ 0.005 Nm).
if(NOT out MATCHES "all     0\\.[1-9][0-9]* -> 0\\.00[0-9]+ ")
  message(FATAL_ERROR "held-out residual did not drop to the noise level:\n${out}")
endif()
file(READ ${OUT}/report.json json)
string(JSON status GET "${json}" status)
string(JSON safe GET "${json}" a_safe)
if(NOT status STREQUAL "converged" OR NOT safe STREQUAL "ON")
  message(FATAL_ERROR "unexpected JSON report: ${status} ${safe}")
endif()
# `--json -` puts the JSON report on standard output and the text report on standard error (as
# recognize, score and tune do), and writes no file named '-'. This initial file also has a
# recognizer: section with a = 0.995: that `a` is the one checked against the measured ringing,
# and the identified file keeps the section, so recognize still reads a = 0.995 from it.
file(READ ${SRC}/calibration/panda-perturbed.yaml perturbed)
file(WRITE ${OUT}/with-recognizer.yaml "${perturbed}recognizer:\n  c1: [8, 8, 4, 4, 2, 2, 1]  # [Nm]\n  a: 0.995\n")
execute_process(COMMAND ${DTEACH} identify ${OUT}/train.h5 --init ${OUT}/with-recognizer.yaml
                -o ${OUT}/kept.yaml --what friction,elasticity --json -
                WORKING_DIRECTORY ${OUT} RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_VARIABLE text)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "identify --json - failed (${rc}): ${text}")
endif()
dteach_absent(${OUT}/-)
string(JSON status GET "${json}" status)
string(JSON a GET "${json}" recognizer_a)
if(NOT status STREQUAL "converged" OR NOT a EQUAL 0.995)
  message(FATAL_ERROR "identify --json -: unexpected JSON on stdout (${status}, a ${a}):\n${json}")
endif()
if(NOT text MATCHES "^identify: converged" OR NOT text MATCHES "recognizer a = 0\\.995: safe"
   OR NOT text MATCHES "wrote [^\n]*kept\\.yaml\n$")
  message(FATAL_ERROR "identify --json -: unexpected report on stderr:\n${text}")
endif()
# A training file also held out is allowed but said: its "held-out" residuals are in-sample.
dteach_run(identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml
           -o ${OUT}/same.yaml --what friction --holdout ${OUT}/./train.h5)
if(NOT err MATCHES "^dteach: warning: held-out log 'excitation' in '[^']*train\\.h5' is also a training log")
  message(FATAL_ERROR "no warning for a held-out log that is also trained on:\n${err}")
endif()
dteach_run(identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml
           -o ${OUT}/other.yaml --what friction --holdout ${OUT}/hold.h5)
if(err MATCHES "warning: held-out")
  message(FATAL_ERROR "a warning for held-out logs that are not trained on:\n${err}")
endif()
dteach_run(recognize ${OUT}/hold.h5 --log excitation --params ${OUT}/kept.yaml --json -)
string(JSON a GET "${out}" params a)
string(JSON c1 GET "${out}" params c1 2)
if(NOT a EQUAL 0.995 OR NOT c1 EQUAL 4)
  message(FATAL_ERROR "the identified file lost the recognizer section: a ${a}, c1[3] ${c1}")
endif()
# The identified calibration (with its model.links) is accepted by the model and the estimator,
# with its friction: the simulated tau_J carries the link-side friction (docs/model.md, "Friction").
# hold.h5 holds 'excitation' and its motor log 'excitation_motor' (theta, dtheta, tau_m in the
# q, dq, tau_J columns): only the link log is estimated, the motor log is copied bit for bit.
dteach_run(estimate ${OUT}/hold.h5 --urdf ${SRC}/calibration/panda.urdf --calibration ${OUT}/ident.yaml
    -o ${OUT}/est.h5)
if(NOT out MATCHES "^estimate: 1 log\\(s\\), [0-9]+ samples, tau_ext by momentum .*; 1 motor log\\(s\\) copied unchanged \\(excitation_motor\\) -> ")
  message(FATAL_ERROR "unexpected estimate output:\n${out}")
endif()
dteach_run(convert ${OUT}/hold.h5 --log excitation_motor -o ${OUT}/motor_in.csv)
dteach_run(convert ${OUT}/est.h5 --log excitation_motor -o ${OUT}/motor_out.csv)
dteach_same_files(${OUT}/motor_in.csv ${OUT}/motor_out.csv "estimate changed the motor log")
dteach_run(convert ${OUT}/est.h5 --log excitation -o ${OUT}/link_out.csv)
file(STRINGS ${OUT}/link_out.csv how REGEX "^# tau_ext_estimator: ")
if(NOT how MATCHES "^# tau_ext_estimator: momentum K=.*, friction, ")
  message(FATAL_ERROR "the link log was not estimated: '${how}'")
endif()
# The identified calibration drives the simulator: a still arm simulated with it holds, at rest,
# tau_J = g(q) + tau_f,link(dq) of that model (the friction ~0: the arm is still), so `dteach
# estimate --method static`, which builds its model from the same file on its own, leaves
# round-off (< 1e-6 Nm per joint); with any other model's g the
# residual is ~0.1-0.5 Nm (tests/sim/scenario_cli.cmake checks that contrast).
file(WRITE ${OUT}/still.yaml "name: still\nduration_s: 1\nnoise: {torque_scale: 0}\ntimeline:\n  - {at: 0, mode: position}\n")
dteach_run(synth scenario ${OUT}/still.yaml --seed 1 --calibration ${OUT}/ident.yaml -o ${OUT}/still.h5)
dteach_run(estimate ${OUT}/still.h5 --method static --calibration ${OUT}/ident.yaml
    -o ${OUT}/still_est.h5)
dteach_run(inspect ${OUT}/still_est.h5 --json -)
foreach(j RANGE 6)
  string(JSON lo GET "${out}" 0 ranges tau_ext ${j} min)
  string(JSON hi GET "${out}" 0 ranges tau_ext ${j} max)
  if(lo LESS -1e-6 OR hi GREATER 1e-6)
    message(FATAL_ERROR "joint ${j}: static residual ${lo} .. ${hi} Nm: not the identified model")
  endif()
endforeach()
# README: identify -> synth dataset --calibration -> tune -> teach, on small inputs.
dteach_run(synth dataset --count 3 --seed 3 --duration 10 --threads 2 --calibration ${OUT}/ident.yaml
    -o ${OUT}/mine.h5)
dteach_run(inspect ${OUT}/mine.h5 --json -)
string(JSON model GET "${out}" 0 metadata sim_model)
string(FIND "${model}" "${OUT}/ident.yaml on the built-in calibration/panda.urdf; dteach identify from" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "the dataset does not record the identified calibration: sim_model = '${model}'")
endif()
dteach_run(tune ${OUT}/mine.h5 --prior ${SRC}/calibration/panda-sim.yaml -o ${OUT}/mine-tuned.yaml --seed 1)
if(NOT out MATCHES "tune: ok")
  message(FATAL_ERROR "tune on the identified robot's dataset:\n${out}")
endif()
dteach_run(teach ${SRC}/datasets/scenarios/teach-example.yaml --calibration ${OUT}/ident.yaml
    --params ${OUT}/mine-tuned.yaml -o ${OUT}/mine-teach --quiet)
if(NOT EXISTS ${OUT}/mine-teach/log.h5)
  message(FATAL_ERROR "teach with the identified model wrote no log:\n${out}")
endif()
dteach_refused("already exists; pass --force"
               identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml -o ${OUT}/ident.yaml)
dteach_refused("--what: 'mass' is not one of inertial, friction, elasticity"
               identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml -o ${OUT}/x.yaml
               --what mass)
