# End to end: `dteach tune --per-state` on the shipped CI dataset writes both sets, `score` then
# reports the force-free set beside the locked one, `teach` and its `replay --log` audit run with
# them and agree; the refusals: a bad per-state section, --per-state with --compare-search.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

dteach_run(tune ${SRC}/datasets/ci --prior ${SRC}/calibration/paper-dcra.yaml -o ${OUT}/P.yaml
           --seed 1 --starts 1 --per-state --json ${OUT}/R.json)
if(NOT out MATCHES "== locked set .*== force_free set ==.*tune: wrote ")
  message(FATAL_ERROR "unexpected tune --per-state output:\n${out}")
endif()
file(READ ${OUT}/P.yaml yaml)
foreach(want "\n  force_free:  #" "\ntuning:\n  schema: dteach.tune/1\n  command: \"dteach tune .* --per-state\""
        "\ntuning_force_free:\n  schema: dteach.tune/1\n" "@force_free1")
  if(NOT yaml MATCHES "${want}")
    message(FATAL_ERROR "P.yaml lacks '${want}':\n${yaml}")
  endif()
endforeach()
file(READ ${OUT}/R.json json)
string(JSON kind TYPE "${json}" force_free)
if(NOT kind STREQUAL "OBJECT")
  message(FATAL_ERROR "R.json has no force_free report:\n${json}")
endif()

dteach_run(score ${SRC}/datasets/ci --params ${OUT}/P.yaml)
if(NOT out MATCHES "params \\(force_free, candidates that began in it\\): c1 ")
  message(FATAL_ERROR "score does not name the force-free set:\n${out}")
endif()
dteach_run(teach ${SRC}/datasets/scenarios/teach-example.yaml --params ${OUT}/P.yaml
           -o ${OUT}/teach)
if(NOT EXISTS ${OUT}/teach/trajectory.h5)
  message(FATAL_ERROR "teach with per-state sets saved no trajectory:\n${out}")
endif()
# The open-loop audit with the same sets decides as the closed loop did, sample for sample.
dteach_run(replay --log ${OUT}/teach/log.h5 --params ${OUT}/P.yaml -o ${OUT}/audit)
if(NOT out MATCHES " 0 samples where the recorded state differs")
  message(FATAL_ERROR "the per-state audit disagrees with the session:\n${out}")
endif()

file(WRITE ${OUT}/bad.yaml "recognizer:\n  force_free:\n    b: 1\n")
dteach_refused("bad.yaml', line 3, column 8: recognizer.force_free.b: unknown key"
               score ${SRC}/datasets/ci --params ${OUT}/bad.yaml)
dteach_refused("--compare-search cannot be combined with --per-state"
               tune ${SRC}/datasets/ci -o ${OUT}/Q.yaml --per-state --compare-search)
