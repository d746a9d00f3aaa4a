# Issue 21: outputs never destroy inputs or lie about success, for every command.
# - No output may be a file the command reads (logs, labels sidecars present or not, params,
#   calibrations, URDFs, scenarios; compared by identity), nor another output of the same run.
# - An existing output is replaced only with --force.
# - A failed write to standard output is exit 2, and then no file output appears.
# - Command-line numbers are range-checked (seeds unsigned, --threads >= 1 or auto).
# Inputs: -DDTEACH=<dteach binary> -DSRC=<source dir> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/logs)
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
set(guard "refusing to overwrite an input")
set(paper ${SRC}/calibration/paper-dcra.yaml)
set(scenario ${SRC}/datasets/scenarios/teach-example.yaml)

# A labelled CSV log (with its hand-made labels sidecar), a copy in a directory, one without.
dteach_run(synth signals --seed 3 --duration 60 -o ${OUT}/log.csv)
set(log ${OUT}/log.csv)
set(labels ${OUT}/log.labels.csv)
if(NOT EXISTS ${labels})
  message(FATAL_ERROR "synth signals wrote no labels sidecar: the sidecar cases test nothing")
endif()
file(READ ${labels} labels_before)
file(COPY ${log} ${labels} DESTINATION ${OUT}/logs)
file(COPY ${log} DESTINATION ${OUT}/bare)
file(COPY ${paper} DESTINATION ${OUT})
set(params ${OUT}/paper-dcra.yaml)

# --- No output replaces a file the command reads, with or without --force --------------------
foreach(force "" "--force")
  dteach_refused("log\\.labels\\.csv.*${guard}" recognize ${log} --csv ${labels} ${force})
  dteach_refused("log\\.labels\\.csv.*${guard}" recognize ${log} --json ${labels} ${force})
  dteach_refused("log\\.labels\\.csv.*${guard}" score ${log} --json ${labels} ${force})
  dteach_refused("log\\.labels\\.csv.*${guard}" inspect ${log} --json ${labels} ${force})
  dteach_refused("log\\.labels\\.csv.*${guard}" recognize ${OUT}/logs --csv ${OUT}/logs/log.labels.csv ${force})
  dteach_refused("${guard}" recognize ${log} --params ${params} --json ${params} ${force})
  dteach_refused("${guard}" score ${log} --params ${params} --json ${params} ${force})
  dteach_refused("${guard}" estimate ${log} -o ${labels} ${force})
  dteach_refused("${guard}" tune ${OUT}/logs -o ${OUT}/logs/log.labels.csv ${force})
  dteach_refused("${guard}" tune ${log} --prior ${params} -o ${params} ${force})
  dteach_refused("${guard}" identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/id.yaml
                 --json ${labels} ${force})
  dteach_refused("${guard}" replay --log ${log} -o ${OUT}/audit --timeline ${labels} ${force})
endforeach()
dteach_absent(${OUT}/id.yaml ${OUT}/audit)
# A sidecar that does not exist yet is read as soon as it does: creating it is refused too.
dteach_refused("bare/log\\.labels\\.csv.*${guard}" recognize ${OUT}/bare/log.csv --csv ${OUT}/bare/log.labels.csv)
dteach_absent(${OUT}/bare/log.labels.csv)
# Files compared by identity: a symlink named like an output is still the scenario it points to.
file(CREATE_LINK ${scenario} ${OUT}/scenario-link.csv SYMBOLIC)
dteach_refused("${guard}" teach ${scenario} -o ${OUT}/teach --timeline ${OUT}/scenario-link.csv --force)
file(CREATE_LINK ${scenario} ${OUT}/scenario-link.h5 SYMBOLIC)
dteach_refused("${guard}" synth scenario ${scenario} --seed 1 -o ${OUT}/scenario-link.h5 --force)
file(READ ${labels} labels_after)
if(NOT labels_after STREQUAL labels_before)
  message(FATAL_ERROR "the labels sidecar ${labels} changed")
endif()
dteach_same_files(${paper} ${params} "the --params file was replaced")

# --- Two outputs of one run on one path --------------------------------------------------------
dteach_refused("--csv output '[^']*e\\.out' is also --json output '[^']*e\\.out'" recognize ${log} --json ${OUT}/e.out --csv ${OUT}/e.out)
dteach_refused("--csv output '[^']*e\\.out' is also --json output" recognize ${log} --json ${OUT}/e.out --csv ${OUT}/./e.out --force)
dteach_absent(${OUT}/e.out)
dteach_refused("--csv '-': standard output is already taken by --json" recognize ${log} --json - --csv -)
dteach_refused("--json output '[^']*T\\.yaml' is also -o output" tune ${OUT}/logs -o ${OUT}/T.yaml --json ${OUT}/T.yaml)

# --- An existing output needs --force, for every command alike ---------------------------------
foreach(cmd "recognize;--json" "recognize;--csv" "score;--json" "inspect;--json")
  list(GET cmd 0 sub)
  list(GET cmd 1 opt)
  set(target ${OUT}/${sub}${opt}.out)
  dteach_run(${sub} ${log} ${opt} ${target})
  file(READ ${target} first)
  file(WRITE ${target} "old")
  dteach_refused("already exists; pass --force" ${sub} ${log} ${opt} ${target})
  file(READ ${target} kept)
  if(NOT kept STREQUAL "old")
    message(FATAL_ERROR "${sub} ${opt}: the refused run replaced ${target}")
  endif()
  dteach_run(${sub} ${log} ${opt} ${target} --force)
  file(READ ${target} again)
  if(NOT again STREQUAL first)
    message(FATAL_ERROR "${sub} ${opt} --force: ${target} differs from the first run's")
  endif()
endforeach()

# --- With a document on standard output the text report moves to standard error -----------------
# (recognize and inspect dropped it; inspect --json FILE printed no text at all.)
dteach_run(recognize ${log})
set(recognize_text "${out}")
dteach_run(inspect ${log})
set(inspect_text "${out}")
foreach(case "recognize;--json;-;recognize_text;{" "recognize;--csv;-;recognize_text;file,"
             "inspect;--json;-;inspect_text;[")
  list(GET case 0 cmd)
  list(GET case 1 opt)
  list(GET case 3 want)
  list(GET case 4 starts)
  dteach_run(${cmd} ${log} ${opt} -)
  string(FIND "${out}" "${starts}" at)
  if(NOT err STREQUAL "${${want}}" OR NOT at EQUAL 0)
    message(FATAL_ERROR "${cmd} ${opt} -: stdout should be the document, stderr the text report "
                        "(the same as without it), got stdout:\n${out}\nstderr:\n${err}")
  endif()
endforeach()
dteach_run(inspect ${log} --json ${OUT}/inspect.json)
if(NOT out STREQUAL "${inspect_text}" OR NOT EXISTS ${OUT}/inspect.json)
  message(FATAL_ERROR "inspect --json FILE: the text report should stay on stdout, got:\n${out}")
endif()
# The report beside a document on stdout only informs: a full standard error fails nothing, and
# the run's file outputs are there (it failed with exit 2 after writing the whole document).
execute_process(COMMAND ${DTEACH} recognize ${log} --json - --csv ${OUT}/stderr-full.csv
                RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_FILE /dev/full)
string(FIND "${o}" "{" at)
if(NOT rc EQUAL 0 OR NOT at EQUAL 0 OR NOT EXISTS ${OUT}/stderr-full.csv)
  message(FATAL_ERROR "recognize --json - 2>/dev/full: exit ${rc}, the CSV output "
                      "${OUT}/stderr-full.csv missing or stdout not the document")
endif()
# --- A failed standard output fails the run, and no file output appears ------------------------
dteach_stdout_full(recognize ${log})
dteach_stdout_full(recognize ${log} --json -)
dteach_stdout_full(recognize ${log} --csv - --json ${OUT}/full.json)
dteach_stdout_full(recognize ${log} --json ${OUT}/full.json)
dteach_stdout_full(score ${log} --json ${OUT}/full-score.json)
dteach_stdout_full(inspect ${log})
dteach_stdout_full(synth signals --seed 1 --duration 60 -o ${OUT}/full.h5)
dteach_stdout_full(synth signals --seed 1 --duration 60 -o ${OUT}/full.csv)
dteach_stdout_full(synth signals --seed 1 --duration 60 --logs 2 -o ${OUT}/fulldir/)
dteach_stdout_full(synth dataset --count 1 --duration 5 --seed 1 --threads 1 -o ${OUT}/full-ds.h5)
dteach_run(synth dataset --count 1 --duration 5 --seed 1 --threads auto -o ${OUT}/ds.h5)
dteach_stdout_full(estimate ${OUT}/ds.h5 -o ${OUT}/full-est.csv)
dteach_stdout_full(estimate ${OUT}/ds.h5 -o ${OUT}/full-est.h5)
dteach_stdout_full(replay --log ${log} -o ${OUT}/full-audit)
dteach_absent(${OUT}/full.json ${OUT}/full-score.json ${OUT}/full.h5 ${OUT}/full.csv
              ${OUT}/full.labels.csv ${OUT}/fulldir ${OUT}/full-ds.h5 ${OUT}/full-est.csv
              ${OUT}/full-est.labels.csv ${OUT}/full-est.h5 ${OUT}/full-audit)

# --- Command-line numbers ----------------------------------------------------------------------
dteach_refused("--seed: '-1' is not an unsigned integer" synth signals --seed -1 -o ${OUT}/neg.h5)
dteach_refused("--seed: '-1' is not an unsigned integer" synth scenario ${scenario} --seed -1 -o ${OUT}/neg.h5)
dteach_refused("--seed: '-1' is not an unsigned integer" synth excitation --seed -1 -o ${OUT}/neg.h5)
dteach_refused("--seed: '-1' is not an unsigned integer" synth dataset --count 1 --seed -1 -o ${OUT}/neg.h5)
dteach_refused("--seed: '-1' is not an unsigned integer" teach ${scenario} --seed -1 -o ${OUT}/neg)
dteach_refused("--seed: '-1' is not an unsigned integer" tune ${OUT}/logs --seed -1 -o ${OUT}/neg.yaml)
dteach_refused("--seed: '1e3' is not an unsigned integer" synth signals --seed 1e3 -o ${OUT}/neg.h5)
# Whole numbers are decimal: CLI11 2.1 read "010" as octal 8 (a different seed, 8 logs for
# 010), "0x10" as 16, and clamped a seed past 2^64 - 1 to it. Leading zeros are the decimal value.
dteach_refused("--seed: '18446744073709551616' is out of range \\(0 to 18446744073709551615\\)"
               synth signals --seed 18446744073709551616 -o ${OUT}/neg.h5)
dteach_refused("--seed: '0x10' is not an unsigned integer \\(decimal digits, 0 or more\\)"
               synth signals --seed 0x10 -o ${OUT}/neg.h5)
dteach_refused("--logs: '0x2' is not an integer \\(decimal digits, a '-' before them allowed\\)"
               synth signals --seed 1 --logs 0x2 -o ${OUT}/neg.h5)
dteach_refused("--count: '99999999999' is out of range \\(-2147483648 to 2147483647\\)"
               synth dataset --count 99999999999 --seed 1 -o ${OUT}/neg.h5)
dteach_refused("--starts: '2\\.5' is not an integer" tune ${OUT}/logs --starts 2.5 -o ${OUT}/neg.yaml)
set(sig synth signals --duration 60)
dteach_run(${sig} --seed 10 --logs 2 -o ${OUT}/seed10.h5)
dteach_run(${sig} --seed 010 --logs 02 -o ${OUT}/seed010.h5)
dteach_run(${sig} --seed 8 --logs 2 -o ${OUT}/seed8.h5)
dteach_same_files(${OUT}/seed10.h5 ${OUT}/seed010.h5 "synth signals --seed 010 --logs 02")
dteach_different_files(${OUT}/seed8.h5 ${OUT}/seed010.h5 "synth signals --seed 010 against --seed 8")
# A number option given text says so in dteach's words (CLI11's "Could not convert: ..." named no
# expected form); a list option says it is one.
dteach_refused("--duration: '1\\.5x' is not a number \\(run with"
               synth signals --seed 1 --duration 1.5x -o ${OUT}/neg.h5)
dteach_refused("--gain: '1,abc' is not a list of numbers separated by ',' \\(run with"
               estimate ${log} --gain 1,abc -o ${OUT}/neg.h5)
# Options that only shape another option's work are refused without it (they did nothing), and a
# parameter set twice is refused as a key twice in a file is (the last one won).
dteach_refused("tune: --search-samples sets the baseline search of --compare-search"
               tune ${log} -o ${OUT}/neg.yaml --search-samples 10)
dteach_refused("tune: --search sets the baseline search" tune ${log} -o ${OUT}/neg.yaml --search random)
dteach_refused("--set a given twice \\('a=0\\.4', 'a=0\\.6'\\): give each parameter once"
               recognize ${log} --set a=0.4 --set a=0.6)
dteach_refused("--set c1 given twice" score ${log} --set c1=8,8 --set " c1 =9,9")
dteach_refused("replay: --via-points picks the points of via-point mode"
               replay ${SRC}/datasets/scenarios/teach-example.yaml -o ${OUT}/neg --via-points 3)
dteach_absent(${OUT}/neg.yaml ${OUT}/neg)
# A window s under one sample period holds no sample: R2/R3 never rejected (log.csv is 100 Hz).
dteach_refused("log 'log': the recognizer's s = 0\\.005 s is shorter than the log's sample period \\(0\\.01 s"
               recognize ${log} --set s=0.005)
dteach_run(recognize ${log} --set s=0.01)
# An empty entry of a list is refused: CLI11 dropped it, so "--gain 1,,2,..." shifted the gains
# onto the wrong joints, and "--what inertial,,friction" read as "inertial,friction".
dteach_refused("--gain: '1,,2,3,4,5,6,7' has an empty entry \\(entries are separated by one ','"
               estimate ${log} --gain 1,,2,3,4,5,6,7 -o ${OUT}/neg.h5)
dteach_refused("--collision-threshold: '5,5,5,5,5,5,5,' has an empty entry"
               replay ${SRC}/datasets/scenarios/teach-example.yaml -o ${OUT}/neg --collision-threshold=5,5,5,5,5,5,5,)
# Every word of an option taking several is checked, not only the first.
dteach_refused("--collision-threshold: '5,,5,5,5' has an empty entry"
               replay --log ${log} -o ${OUT}/neg --collision-threshold 5,5,5 5,,5,5,5)
dteach_refused("--what: ',friction' has an empty entry"
               identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/neg.yaml --what ,friction)
dteach_absent(${OUT}/neg.h5 ${OUT}/neg ${OUT}/neg.yaml)
# A value given is checked, whatever it is: a negative or NaN double-tap weight was taken for the
# option not given (its old sentinel), and the default mix generated.
foreach(w -1 nan)
  dteach_refused("dataset option locked\\.double_tap = ${w}: must be a finite number >= 0"
                 synth dataset --count 1 --seed 1 --double-tap-weight ${w} -o ${OUT}/neg.h5)
endforeach()
# An option that does nothing in the run asked for is refused, not silently ignored.
dteach_refused("replay --log: --seed is for the closed loop" replay --log ${log} -o ${OUT}/neg --seed 3)
dteach_refused("--compression is for HDF5 outputs; this run writes CSV"
               convert ${OUT}/seed10.h5 -o ${OUT}/neg.csv --log signals_000 --compression none)
dteach_refused("--loss-scale applies to --loss huber or cauchy"
               identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/neg.yaml --loss-scale 0.5)
dteach_absent(${OUT}/neg.csv)
# A flag given a value that is not true / false says so (not "is not a number").
dteach_refused("--force: 'abc': a flag takes no value \\(or true / false\\)"
               synth signals --seed 1 -o ${OUT}/neg.h5 --force=abc)
# identify's training and held-out logs are two lists: one file in both counts once in each (it
# was refused as "given twice"); the run goes on to what it really lacks.
dteach_refused("file '[^']*log\\.csv', log 'log': no tau_J column \\(identification needs"
               identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/neg.yaml --holdout ${log} --no-sanity)
# An output inside the run's output directory, spelled otherwise, or in a parent created with
# it, is not refused for its directory being missing yet.
dteach_run(teach ${scenario} -o ${OUT}/tnew --timeline ${OUT}/./tnew/t.json)
dteach_run(teach ${scenario} -o ${OUT}/tpar/sub --timeline ${OUT}/tpar/t.json)
if(NOT EXISTS ${OUT}/tnew/t.json OR NOT EXISTS ${OUT}/tpar/t.json)
  message(FATAL_ERROR "teach --timeline inside the new output directory was not written")
endif()
# identify and estimate work on logs in memory; a log without tau_J is named with its file.
dteach_refused("file '[^']*log\\.csv', log 'log': no tau_J column \\(identification needs the joint torques\\)\n$"
               identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/neg.yaml --no-sanity)
dteach_refused("file '[^']*log\\.csv', log 'log': no tau_J column \\(the payload fit needs"
               identify ${log} --init ${SRC}/calibration/panda.yaml -o ${OUT}/neg.yaml --payload-only --no-sanity)
foreach(t -3 0 two)
  dteach_refused("--threads: '${t}': expected a thread count >= 1 or 'auto'"
                 synth dataset --count 1 --seed 1 --threads ${t} -o ${OUT}/neg.h5)
endforeach()
# Range options: LO,HI read by one parser, refused naming the command, the option and the value,
# with the default as the example; order and bounds are the options' validate().
foreach(v 0.2 0.1,0.2,0.3 a,0.3 0.1,inf 0.1,)
  dteach_refused("synth dataset --interval: '${v}': expected LO,HI \\(two finite numbers, e\\.g\\. 0\\.1,0\\.3\\)\n"
                 synth dataset --count 1 --seed 1 --interval ${v} -o ${OUT}/neg.h5)
  dteach_refused("synth dataset --second-ratio: '${v}': expected LO,HI \\(two finite numbers, e\\.g\\. 0\\.85,1\\.1\\)\n"
                 synth dataset --count 1 --seed 1 --second-ratio ${v} -o ${OUT}/neg.h5)
endforeach()
# An option given with an empty value is a mistake, refused as any bad value (not taken for "not
# given", which keeps the default).
foreach(o "--second-ratio;0\\.4,1\\.1" "--resonance-hz;30,45" "--damping-ratio;0\\.05,0\\.1"
          "--fast-interval;0\\.04,0\\.08")
  list(GET o 0 option)
  list(GET o 1 example)
  dteach_refused_empty("synth signals ${option}: '': expected LO,HI \\(two finite numbers, e\\.g\\. ${example}\\)\n$"
                       ${option} synth signals --seed 1 -o ${OUT}/neg.h5)
endforeach()
foreach(option --interval --second-ratio)
  dteach_refused_empty("synth dataset ${option}: '': expected LO,HI"
                       ${option} synth dataset --count 1 --seed 1 -o ${OUT}/neg.h5)
endforeach()
# "--name=" is the option with an empty value, not the option taking the next argument as its
# value (CLI11's own reading: the next option's name was then the value, and the error named
# another option); an empty number is refused, not read as 0, and so is any other empty value,
# never taken as the option not given: an empty --payload ran without one, --log= recognized
# every log, --json= wrote no JSON.
dteach_refused("synth dataset --second-ratio: '': expected LO,HI"
               synth dataset --count 1 --seed 1 --second-ratio= -o ${OUT}/neg.h5)
dteach_refused("--payload: an empty value; expected M,X,Y,Z\\|PRESET\\|FILE \\(run with"
               synth dataset --count 1 --seed 1 --payload= -o ${OUT}/neg.h5)
dteach_refused("--log: an empty value; expected NAME \\(run with"
               recognize ${SRC}/datasets/ci --log=)
dteach_refused_empty("--json: an empty value; expected FILE\\|- \\(run with" --json
                     score ${SRC}/datasets/ci)
dteach_refused("--zero-offset: an empty value; expected none\\|start\\|standstill \\(run with"
               recognize ${SRC}/datasets/ci --zero-offset=)
dteach_refused_empty("PATH: an empty value \\(run with" "" recognize)
# The whole type name, colon and all; for an option with CLI11's default name, its choices.
dteach_refused("--compression: an empty value; expected none\\|deflate\\[:LEVEL\\]\\|lz4\\|zstd \\(run"
               synth signals --seed 1 --compression= -o ${OUT}/neg.h5)
dteach_refused("--loss: an empty value; expected one of \\{none,huber,cauchy\\} \\(run"
               identify ${SRC}/datasets/ci --loss=)
dteach_refused("--c2-mode: an empty value; expected constant\\|decay \\(run"
               tune ${SRC}/datasets/ci --c2-mode= -o ${OUT}/neg.yaml)
dteach_refused("--count: an empty value is not a number"
               synth dataset --count= --seed 1 -o ${OUT}/neg.h5)
dteach_refused_empty("--duration: an empty value is not a number"
                     --duration synth dataset --count 1 --seed 1 -o ${OUT}/neg.h5)
dteach_refused_empty("--rate: an empty value is not a number"
                     --rate synth signals --seed 1 -o ${OUT}/neg.h5)
dteach_refused("dataset option interval.range = \\[0\\.3, 0\\.1\\]: must be a range lo <= hi"
               synth dataset --count 1 --seed 1 --interval 0.3,0.1 -o ${OUT}/neg.h5)
dteach_refused("dataset option second_ratio = \\[1, 6\\]: must be a range lo <= hi within \\[0, 5\\]"
               synth dataset --count 1 --seed 1 --second-ratio 1,6 -o ${OUT}/neg.h5)
# Given ranges take effect, and giving the defaults is the same as giving nothing.
set(ds synth dataset --count 2 --seed 1 --duration 5 --threads 1)
dteach_run(${ds} -o ${OUT}/ds_default.h5)
dteach_run(${ds} --interval 0.1,0.3 --second-ratio 0.85,1.1 -o ${OUT}/ds_given_default.h5)
dteach_run(${ds} --interval 0.2,0.25 --second-ratio 0.5,0.6 -o ${OUT}/ds_ranges.h5)
dteach_same_files(${OUT}/ds_default.h5 ${OUT}/ds_given_default.h5
                  "synth dataset with the default ranges given")
dteach_run(synth dataset --count=2 --seed=1 --duration=5 --threads=1 --output=${OUT}/ds_equals.h5)
dteach_same_files(${OUT}/ds_default.h5 ${OUT}/ds_equals.h5 "synth dataset with --name=value")
# A flag given "--force=" stays the flag (it takes no value to be empty).
dteach_run(synth dataset --count=2 --seed=1 --duration=5 --threads=1 --output=${OUT}/ds_equals.h5
           --force=)
dteach_same_files(${OUT}/ds_default.h5 ${OUT}/ds_equals.h5 "synth dataset with --force=")
# "-o=x" is refused in one line before anything runs: CLI11 (and getopt) read its value as "=x",
# so the output was a file named "=x" (run in ${OUT}: neither name may appear there).
execute_process(COMMAND ${DTEACH} synth signals --seed 1 -o=eq.h5 WORKING_DIRECTORY ${OUT}
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
_dteach_expect_refusal("${rc}" "${e}" "-o=eq\\.h5: a short option takes its value after a space \\(-o eq\\.h5\\) or as --output=eq\\.h5; a value that really starts with '=' goes after a space \\(-o =eq\\.h5\\)\n$"
                       "synth signals -o=eq.h5")
dteach_absent(${OUT}/=eq.h5 ${OUT}/eq.h5)
# A request for help wins over that refusal, before or after it, as over CLI11's own errors: the
# subcommand's help, exit 0, nothing written.
foreach(order "-o=eq.h5;--help" "-h;-o=eq.h5")
  execute_process(COMMAND ${DTEACH} synth signals --seed 1 ${order} WORKING_DIRECTORY ${OUT}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  if(NOT rc EQUAL 0 OR NOT o MATCHES "-o,--output" OR NOT e STREQUAL "")
    message(FATAL_ERROR "synth signals ${order}: want its help and exit 0, got exit ${rc}\n${o}${e}")
  endif()
  dteach_absent(${OUT}/=eq.h5 ${OUT}/eq.h5)
endforeach()
# But a "-h" that is an option's value (CLI11 takes it as the value, whatever it looks like) asks
# for no help: the refusal stands (it was cleared, and "=eq.h5" written with logs named "-h_...").
# Nor is a "--" there the end of the options (CLI11 reads -o=eq.h5 after it all the same).
foreach(help -h --help --)
  execute_process(COMMAND ${DTEACH} synth dataset --count 1 --seed 1 --name ${help} -o=eq.h5
                  WORKING_DIRECTORY ${OUT} RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
  _dteach_expect_refusal("${rc}" "${e}" "-o=eq\\.h5: a short option takes its value after a space"
                         "synth dataset --name ${help} -o=eq.h5")
  dteach_absent(${OUT}/=eq.h5 ${OUT}/eq.h5)
endforeach()
dteach_refused("-o=: a short option takes its value after a space \\(-o FILE\\)\n$"
               synth dataset --count 1 --seed 1 -o=)
dteach_different_files(${OUT}/ds_default.h5 ${OUT}/ds_ranges.h5
                       "synth dataset with --interval and --second-ratio")
dteach_absent(${OUT}/neg.h5 ${OUT}/neg ${OUT}/neg.yaml)

# A log file given twice (twice by name, by another spelling, through a link, or in a directory
# given too) is refused, naming both: its logs were scored (or tuned on) twice, counted as more.
dteach_refused("file '[^']*log\\.csv' is also given as '[^']*log\\.csv': its logs would count twice"
               score ${log} ${log})
dteach_refused("file '[^']*logs/log\\.csv' is also given as '[^']*logs/log\\.csv' \\(in directory '[^']*logs'\\)"
               score ${OUT}/logs ${OUT}/logs/log.csv)
file(CREATE_LINK ${log} ${OUT}/log-link.csv SYMBOLIC)
dteach_refused("file '[^']*log-link\\.csv' is also given as '[^']*/log\\.csv'"
               recognize ${log} ${OUT}/log-link.csv)
dteach_refused("is also given as" tune ${log} ${OUT}/logs/../log.csv -o ${OUT}/neg.yaml)
# A hard link is the same file under another name: its path differs, its inode does not.
file(CREATE_LINK ${log} ${OUT}/log-hard.csv)
dteach_refused("file '[^']*log-hard\\.csv' is also given as '[^']*/log\\.csv'"
               score ${log} ${OUT}/log-hard.csv)
# An output in a directory that does not exist is refused before any work, naming the option and
# the directory (the write failed at the end, naming its temporary file twice over).
dteach_refused("--json output '[^']*nodir/x\\.json': directory '[^']*nodir' does not exist\n$"
               recognize ${log} --json ${OUT}/nodir/x.json)
dteach_refused("--csv output '[^']*log\\.csv/x\\.csv': '[^']*log\\.csv' is not a directory\n$"
               recognize ${log} --csv ${log}/x.csv)
dteach_refused("output '[^']*nodir/x\\.h5': directory '[^']*nodir' does not exist\n$"
               synth signals --seed 1 -o ${OUT}/nodir/x.h5)
# convert too (it created the missing directories of a CSV file, silently); a directory output
# named with a trailing '/' is still created.
dteach_refused("output '[^']*nodir/x\\.csv': directory '[^']*nodir' does not exist\n$"
               convert ${OUT}/seed10.h5 -o ${OUT}/nodir/x.csv --log signals_000)
dteach_refused("output '[^']*nodir/x\\.h5': directory '[^']*nodir' does not exist\n$"
               convert ${log} -o ${OUT}/nodir/x.h5)
dteach_absent(${OUT}/nodir)
# A writer's error names the output asked for, not its temporary (".x.tmp-PID-N.h5"; CSV and
# estimate: cli_test.cpp, WriterErrorsNameTheOutputNotItsTemporary).
dteach_refused("file '[^']*/neg\\.h5', log 'a/b': HDF5 writer: log name is not a valid HDF5 group name"
               synth excitation --seed 1 --duration 5 --name a/b -o ${OUT}/neg.h5)

# DTEACH_SIMD picks the block recognizer's kernels, never its results: the score report of
# datasets/ci is the same bytes with the SSE2 forms as with the CPU's best; a value it does not
# know is a one-line refusal.
dteach_run(score ${SRC}/datasets/ci --json ${OUT}/score-best.json)
execute_process(COMMAND ${CMAKE_COMMAND} -E env DTEACH_SIMD=sse2
                        ${DTEACH} score ${SRC}/datasets/ci --json ${OUT}/score-sse2.json
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "DTEACH_SIMD=sse2 dteach score failed (${rc}): ${e}")
endif()
dteach_same_files(${OUT}/score-best.json ${OUT}/score-sse2.json "score with DTEACH_SIMD=sse2")
execute_process(COMMAND ${CMAKE_COMMAND} -E env DTEACH_SIMD=bogus ${DTEACH} score ${SRC}/datasets/ci
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
_dteach_expect_refusal("${rc}" "${e}" "environment variable DTEACH_SIMD: 'bogus' is not one of sse2, avx2"
                       "DTEACH_SIMD=bogus dteach score")
