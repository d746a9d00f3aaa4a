# End to end: `dteach synth signals` (4 labelled logs), `dteach tune` twice with the same seed
# (byte-identical calibration and JSON report), `dteach score --params` on the result, and the
# refusals: an existing output or --json report without --force, a single-log input.
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT})
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

dteach_run(synth signals --seed 3 --logs 4 --duration 60 -o ${OUT}/X.h5)
# One start keeps this test to a few seconds (four starts take ~5 s per run on 2 vCPU).
set(tune tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml -o ${OUT}/T.yaml --seed 1
    --starts 1 --json ${OUT}/R.json)
dteach_run(${tune})
if(NOT out MATCHES "tune: wrote ")
  message(FATAL_ERROR "unexpected tune output:\n${out}")
endif()
file(READ ${OUT}/T.yaml yaml1)
file(READ ${OUT}/R.json json1)
dteach_run(${tune} --force)
file(READ ${OUT}/T.yaml yaml2)
file(READ ${OUT}/R.json json2)
if(NOT yaml1 STREQUAL yaml2)
  message(FATAL_ERROR "same data and seed gave different calibrations:\n${yaml1}\n---\n${yaml2}")
endif()
if(NOT json1 STREQUAL json2)
  message(FATAL_ERROR "same data and seed gave different JSON reports")
endif()
# Any thread count gives the same bytes (docs/tuning.md, "Threads").
dteach_run(tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml -o ${OUT}/T1.yaml --seed 1
           --starts 1 --json ${OUT}/R1.json --threads 1)
dteach_run(tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml -o ${OUT}/T2.yaml --seed 1
           --starts 1 --json ${OUT}/R2.json --threads 2)
file(READ ${OUT}/R1.json json_t1)
file(READ ${OUT}/R2.json json_t2)
file(READ ${OUT}/T1.yaml yaml_t1)
file(READ ${OUT}/T2.yaml yaml_t2)
string(REPLACE "T1.yaml" "T.yaml" yaml_t1 "${yaml_t1}")  # the command names its output
string(REPLACE "T2.yaml" "T.yaml" yaml_t2 "${yaml_t2}")
if(NOT yaml_t1 STREQUAL yaml1 OR NOT yaml_t2 STREQUAL yaml1 OR NOT json_t1 STREQUAL json1
   OR NOT json_t2 STREQUAL json1)
  message(FATAL_ERROR "--threads 1 and --threads 2 gave different outputs:\n${yaml_t1}\n---\n${yaml_t2}")
endif()
dteach_refused("'0': expected a thread count >= 1 or 'auto'"
               tune ${OUT}/X.h5 -o ${OUT}/threads0.yaml --threads 0)
string(JSON schema GET "${json1}" schema)
if(NOT schema STREQUAL "dteach.tune-report/1" OR NOT yaml1 MATCHES "tuning:\n  schema: dteach.tune/1\n")
  message(FATAL_ERROR "unexpected schemas: ${schema}")
endif()
# The tuned calibration is accepted by the scorer.
dteach_run(score ${OUT}/X.h5 --params ${OUT}/T.yaml)

# Refusals, before any work and without touching the existing files.
dteach_refused("T\\.yaml' already exists; pass --force" ${tune})
dteach_refused("R\\.json' already exists; pass --force"
        tune ${OUT}/X.h5 --prior ${SRC}/calibration/paper-dcra.yaml -o ${OUT}/new.yaml --seed 1
        --json ${OUT}/R.json)
if(EXISTS ${OUT}/new.yaml)
  message(FATAL_ERROR "a refused run wrote its calibration")
endif()
file(READ ${OUT}/R.json json3)
if(NOT json3 STREQUAL json1)
  message(FATAL_ERROR "a refused run changed the existing JSON report")
endif()
dteach_run(synth signals --seed 3 --logs 1 --duration 10 -o ${OUT}/one.h5)
dteach_refused("1 log: need at least two" tune ${OUT}/one.h5 -o ${OUT}/one.yaml)
dteach_refused("a \\(fixed\\) = 5: must be in a_range" tune ${OUT}/X.h5 -o ${OUT}/fix.yaml --fix a=5)
