# End-to-end payload identification (docs/identification.md, "Payload identification"):
# `synth excitation --payload` (a 1.5 kg off-centre point load, 10 s, no taps), then
# `identify --payload-only` with the arm held at calibration/panda.yaml, then `dteach estimate`
# of a simulated rest log with that load: with the identified payload file the standstill tau_ext
# stays at the sensor noise, without it (the default model has no payload) it does not.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
set(load 1.5,0.04,-0.03,0.1)
dteach_run(synth excitation --seed 3 --duration 10 --taps 0 --payload ${load} -o ${OUT}/exc.h5)
dteach_run(identify ${OUT}/exc.h5 --init ${SRC}/calibration/panda.yaml --payload-only
           -o ${OUT}/load.yaml)
# The summary line names mass and CoM with standard errors (mm): 1.5 kg at (40, -30, 100) mm.
if(NOT out MATCHES "^identify payload: 1\\.(49[89]|50[01])[0-9] \\+- [0-9.e-]+ kg, CoM \\((39|40)\\.[0-9], -(29|30)\\.[0-9], (99|100)\\.[0-9]\\) \\+- \\([0-9.e-]+, [0-9.e-]+, [0-9.e-]+\\) mm"
   OR NOT out MATCHES "wrote [^\n]*load\\.yaml")
  message(FATAL_ERROR "unexpected identify --payload-only output:\n${out}")
endif()
# A rest log (3 s held in position at a pose where gravity loads joints 2, 4 and 6).
file(WRITE ${OUT}/rest.yaml "name: rest
duration_s: 3
initial_q: [0.3, -0.4, 0.2, -2.0, 0.3, 1.8, 0.5]
rates: {physics_hz: 1000, control_hz: 1000, log_hz: 100}
timeline:
  - {at: 0.0, mode: position}
")
dteach_run(synth scenario ${OUT}/rest.yaml --seed 1 --payload ${load} -o ${OUT}/rest.h5)
dteach_run(estimate ${OUT}/rest.h5 -o ${OUT}/with.h5 --payload ${OUT}/load.yaml)
if(NOT out MATCHES "payload identified: 1\\.[45]")
  message(FATAL_ERROR "estimate does not name the identified payload:\n${out}")
endif()
dteach_run(estimate ${OUT}/rest.h5 -o ${OUT}/without.h5)
# Largest |tau_ext| over the rest log and the joints: bound 0.15 Nm = 5 x the 0.03 Nm sensor noise
# sd (calibration/panda.yaml torque_noise); the unmodelled 1.5 kg load leaves several Nm on joint 2.
function(max_abs_tau_ext file result)
  dteach_run(inspect ${file} --json -)
  set(worst 0)
  foreach(j RANGE 6)
    foreach(end min max)
      string(JSON v GET "${out}" 0 ranges tau_ext ${j} ${end})
      if(v LESS 0)
        string(REGEX REPLACE "^-" "" v "${v}")
      endif()
      if(v GREATER worst)
        set(worst ${v})
      endif()
    endforeach()
  endforeach()
  set(${result} ${worst} PARENT_SCOPE)
endfunction()
max_abs_tau_ext(${OUT}/with.h5 with)
max_abs_tau_ext(${OUT}/without.h5 without)
if(NOT with LESS 0.15 OR NOT without GREATER 1.0)
  message(FATAL_ERROR "rest offsets: with the identified payload ${with} Nm (want < 0.15), "
                      "without ${without} Nm (want > 1)")
endif()
# The payload file is also a calibration's model.payload: the same rest offsets from a
# calibration carrying it.
file(READ ${SRC}/calibration/panda.yaml cal)
file(STRINGS ${OUT}/load.yaml lines REGEX "^  ")
string(REPLACE ";" "\n  " body "${lines}")
string(REPLACE "\nmodel:\n" "\nmodel:\n  payload:\n  ${body}\n" cal "${cal}")
file(WRITE ${OUT}/cal.yaml "${cal}")
dteach_run(estimate ${OUT}/rest.h5 -o ${OUT}/cal.h5 --calibration ${OUT}/cal.yaml)
max_abs_tau_ext(${OUT}/cal.h5 via_cal)
if(NOT via_cal EQUAL with)
  message(FATAL_ERROR "model.payload from the file: ${via_cal} Nm, --payload FILE: ${with} Nm")
endif()
# Refusals: --payload-inertia alone, --json with --payload-only, the arm fit's options.
dteach_refused("--payload-inertia: needs --payload-only" identify ${OUT}/exc.h5
               --init ${SRC}/calibration/panda.yaml -o ${OUT}/x.yaml --payload-inertia)
dteach_refused("--payload-only: --holdout and --json" identify ${OUT}/exc.h5
               --init ${SRC}/calibration/panda.yaml -o ${OUT}/x.yaml --payload-only --json -)
# The arm fit's options are refused, not silently ignored.
dteach_refused("--payload-only: --what, --loss, --threads not used by the payload fit" identify
               ${OUT}/exc.h5 --init ${SRC}/calibration/panda.yaml -o ${OUT}/x.yaml --payload-only
               --what inertial --loss huber --threads 2)
dteach_absent(${OUT}/x.yaml)
