# End-to-end: `dteach synth excitation` (training with taps, held-out without), `dteach identify`
# from the deliberately perturbed calibration/panda-perturbed.yaml with --holdout and --json, then
# `dteach estimate` with the identified calibration; and the refusals (bad --what, existing output).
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
# The identified calibration (with its model.links) is accepted by the model and the estimator.
dteach_run(estimate ${OUT}/hold.h5 --urdf ${SRC}/calibration/panda.urdf --calibration ${OUT}/ident.yaml
    --no-friction -o ${OUT}/est.h5)
dteach_refused("already exists; pass --force"
               identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml -o ${OUT}/ident.yaml)
dteach_refused("--what: 'mass' is not one of inertial, friction, elasticity"
               identify ${OUT}/train.h5 --init ${SRC}/calibration/panda-perturbed.yaml -o ${OUT}/x.yaml
               --what mass)
