# End to end (issue 15's "done when", first part; the README's payload and offset lines): a session
# simulated with the Franka Hand on the flange (plant and observer carry it, so its tau_ext is the
# clean reference) is re-estimated as a real robot's estimate would be: by an observer without the
# hand, and by one given `--payload franka-hand`, each plus per-joint standstill offsets of 0.3-0.9
# Nm (tests/estimator/add_offsets.py). With the payload and `--zero-offset standstill` the tuned
# recognizer takes exactly the clean log's double taps (joints and decision times); without them
# it takes none (the issue's measured failure). Also: the README's teach line with both options,
# and the open-loop audit of an offset teaching log with --zero-offset / --teach-force.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir> -DPYTHON=<python3>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/csv)
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
set(offsets 0.6,-0.9,0.3,0.8,-0.5,0.4,-0.7)  # [Nm], joints 1-7
set(tuned ${SRC}/calibration/tuned.yaml)

function(add_offsets in out)
  execute_process(COMMAND ${PYTHON} ${SRC}/tests/estimator/add_offsets.py ${in} ${out} ${offsets}
                  RESULT_VARIABLE rc ERROR_VARIABLE e)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "add_offsets.py ${in}: ${e}")
  endif()
endfunction()

# The recognized events of `dteach recognize ARGS --csv FILE` as "joint@t_decided" items.
function(recognized var)
  dteach_run(recognize ${ARGN})
  set(out_text "${out}" PARENT_SCOPE)
  file(STRINGS ${OUT}/events.csv rows REGEX ",recognized,recognized,")
  set(items "")
  foreach(r IN LISTS rows)
    string(REPLACE "," ";" cells "${r}")
    list(GET cells 4 joint)
    list(GET cells 13 t_decided)
    list(APPEND items "${joint}@${t_decided}")
  endforeach()
  set(${var} "${items}" PARENT_SCOPE)
endfunction()

# The simulated session with the hand; the summary line names the payload.
dteach_run(synth scenario ${SRC}/datasets/scenarios/paper-section3c.yaml --seed 1
           --payload franka-hand -o ${OUT}/hand.h5)
if(NOT out MATCHES "robot model: .*payload franka-hand: 0.73 kg, CoM \\(-0.00707")
  message(FATAL_ERROR "synth scenario does not name the payload:\n${out}")
endif()
# The real robot's estimate: the observer without the hand, and (the README line) with it.
dteach_run(estimate ${OUT}/hand.h5 -o ${OUT}/nohand_est.h5)
if(out MATCHES "robot model:")
  message(FATAL_ERROR "estimate without model options names a model:\n${out}")
endif()
dteach_run(estimate ${OUT}/hand.h5 --payload franka-hand -o ${OUT}/hand_est.h5)
if(NOT out MATCHES "payload franka-hand")
  message(FATAL_ERROR "estimate --payload franka-hand does not name it:\n${out}")
endif()
foreach(f hand_est nohand_est)
  dteach_run(convert ${OUT}/${f}.h5 -o ${OUT}/csv/${f}.csv)
endforeach()
add_offsets(${OUT}/csv/hand_est.csv ${OUT}/csv/hand_off.csv)
add_offsets(${OUT}/csv/nohand_est.csv ${OUT}/csv/nohand_off.csv)

recognized(clean ${OUT}/hand.h5 --params ${tuned} --csv ${OUT}/events.csv --force)
list(LENGTH clean n)
if(NOT n EQUAL 5)
  message(FATAL_ERROR "the clean log's five double taps: ${clean}")
endif()
# The README line: payload in the observer, offsets removed.
recognized(fixed ${OUT}/csv/hand_off.csv --params ${tuned} --zero-offset standstill
           --csv ${OUT}/events.csv --force)
if(NOT fixed STREQUAL clean)
  message(FATAL_ERROR "with --payload and --zero-offset standstill: ${fixed}, clean: ${clean}")
endif()
# Without them: none (the offsets keep joint 7 above its 0.31 Nm c1 and the zero-force integral
# above e_f, the missing hand adds 3.3 Nm on joint 4).
recognized(raw ${OUT}/csv/nohand_off.csv --params ${tuned} --csv ${OUT}/events.csv --force)
recognized(raw_hand ${OUT}/csv/hand_off.csv --params ${tuned} --csv ${OUT}/events.csv --force)
list(LENGTH raw n_raw)
list(LENGTH raw_hand n_raw_hand)
if(NOT n_raw EQUAL 0 OR NOT n_raw_hand EQUAL 0)
  message(FATAL_ERROR "offsets must defeat the tuned thresholds: no payload ${raw}, payload ${raw_hand}")
endif()
# Offset removal alone cannot replace the payload: the hand's error depends on the pose.
recognized(no_payload ${OUT}/csv/nohand_off.csv --params ${tuned} --zero-offset standstill
           --csv ${OUT}/events.csv --force)
if(no_payload STREQUAL clean)
  message(FATAL_ERROR "without the payload the offset removal alone should not suffice here")
endif()
# Default (none): byte-identical to a run without the option.
dteach_run(recognize ${OUT}/csv/hand_off.csv --params ${tuned} --json ${OUT}/a.json)
dteach_run(recognize ${OUT}/csv/hand_off.csv --params ${tuned} --zero-offset none --json ${OUT}/b.json)
dteach_same_files(${OUT}/a.json ${OUT}/b.json "--zero-offset none")

# The README's teach line; then the open-loop audit of that session with offsets: without removal
# it never locks ("no teaching force" needs ||tau_ext|| <= 0.1 Nm), with it the same decisions as
# the clean log, and --teach-force is an option of the audit.
dteach_run(teach ${SRC}/datasets/scenarios/teach-example.yaml --payload franka-hand
           --zero-offset standstill -o ${OUT}/hand_teach)
if(NOT out MATCHES "double tap \\(joint 4.*no teaching force for 1.00 s.*trajectory saved"
   OR NOT out MATCHES "payload franka-hand" OR NOT out MATCHES "offset removal: standstill")
  message(FATAL_ERROR "teach --payload franka-hand --zero-offset standstill:\n${out}")
endif()
dteach_run(convert ${OUT}/hand_teach/log.h5 -o ${OUT}/csv/teach.csv)
add_offsets(${OUT}/csv/teach.csv ${OUT}/csv/teach_off.csv)
dteach_run(replay --log ${OUT}/csv/teach_off.csv -o ${OUT}/audit_raw)
if(out MATCHES "no teaching force")
  message(FATAL_ERROR "the offset log should never lock for lack of teaching force:\n${out}")
endif()
dteach_run(replay --log ${OUT}/csv/teach_off.csv --zero-offset standstill -o ${OUT}/audit)
if(NOT out MATCHES "no teaching force for 1.00 s.*0 samples where the recorded state differs")
  message(FATAL_ERROR "audit with --zero-offset standstill:\n${out}")
endif()
dteach_run(replay --log ${OUT}/csv/teach_off.csv --zero-offset standstill --teach-force 0.15
           -o ${OUT}/audit_force)
if(NOT out MATCHES "\\|\\|tau_ext\\|\\| <= 0.15 Nm")
  message(FATAL_ERROR "audit --teach-force 0.15:\n${out}")
endif()
dteach_refused("--teach-force is for the teaching audit" replay --log ${OUT}/csv/teach_off.csv
               --trajectory ${OUT}/hand_teach/trajectory.h5 --teach-force 0.2 -o ${OUT}/audit_pb)
dteach_refused("--payload is for the closed loop" replay --log ${OUT}/csv/teach_off.csv
               --payload franka-hand -o ${OUT}/audit_pl)
dteach_refused("--payload '1,2': 2 numbers, expected 4" estimate ${OUT}/hand.h5 --payload 1,2
               -o ${OUT}/bad.h5)
dteach_refused("payload '0.5,0,0,x'|'x' is not a finite number" estimate ${OUT}/hand.h5
               --payload 0.5,0,0,x -o ${OUT}/bad.h5)
dteach_refused("--payload: payload '-1,0,0,0' mass = -1: must be a finite number >= 0 \\[kg\\]" estimate ${OUT}/hand.h5 --payload -1,0,0,0 -o ${OUT}/bad.h5)
