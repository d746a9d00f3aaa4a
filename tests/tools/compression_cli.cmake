# End to end: `--compression` on the HDF5 writers (docs/formats.md). The same synthetic log is
# written with none, deflate:9 and lz4 (Debian's hdf5-filter-plugin, which scripts/setup installs)
# by `synth signals`, and a CSV log by `convert`; every file reads back through `convert` to
# byte-identical CSV; the sizes order as the codecs do; the lz4 file really needs its plugin; and
# zstd without its plugin is one line, exit 2 and no file.
# Inputs: -DDTEACH=<dteach binary> -DOUT=<scratch dir>
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/noplugins)
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)

set(codecs none deflate:9 lz4)
foreach(c ${codecs})
  string(REPLACE ":" "" n ${c})
  dteach_run(synth signals --seed 3 --duration 40 --compression ${c} -o ${OUT}/sig-${n}.h5)
  # Into a directory of its own, under the same names (log.csv and its log.labels.csv).
  file(MAKE_DIRECTORY ${OUT}/csv-${n})
  dteach_run(convert ${OUT}/sig-${n}.h5 -o ${OUT}/csv-${n}/log.csv)
  file(SIZE ${OUT}/sig-${n}.h5 size_${n})
endforeach()
file(GLOB csvs RELATIVE ${OUT}/csv-none ${OUT}/csv-none/*.csv)
list(LENGTH csvs ncsv)
if(ncsv LESS 2)
  message(FATAL_ERROR "convert wrote ${ncsv} CSV files (want the log and its labels): ${csvs}")
endif()
foreach(f ${csvs})
  dteach_same_files(${OUT}/csv-none/${f} ${OUT}/csv-deflate9/${f} "none vs deflate:9 read back")
  dteach_same_files(${OUT}/csv-none/${f} ${OUT}/csv-lz4/${f} "none vs lz4 read back")
endforeach()
# Shuffled doubles: deflate at level 9 compresses more than lz4 (a fast byte-oriented LZ coder
# without entropy coding), which compresses more than nothing: measured 743 / 498 / 472 kB for this
# 40 s log, each step a margin of 5 % or more (the sizes are printed).
message(STATUS "sizes: none ${size_none}, lz4 ${size_lz4}, deflate:9 ${size_deflate9} bytes")
if(NOT size_none GREATER size_lz4 OR NOT size_lz4 GREATER size_deflate9)
  message(FATAL_ERROR "sizes not ordered none > lz4 > deflate:9: ${size_none} ${size_lz4} "
                      "${size_deflate9}")
endif()

# CSV -> HDF5 with each codec -> CSV: the same bytes as the CSV it came from.
set(src ${OUT}/csv-none/log.csv)
foreach(c ${codecs})
  string(REPLACE ":" "" n ${c})
  dteach_run(convert ${src} --compression ${c} -o ${OUT}/conv-${n}.h5)
  file(MAKE_DIRECTORY ${OUT}/back-${n})
  dteach_run(convert ${OUT}/conv-${n}.h5 -o ${OUT}/back-${n}/log.csv)
  dteach_same_files(${src} ${OUT}/back-${n}/log.csv "CSV -> ${c} HDF5 -> CSV")
  dteach_same_files(${OUT}/csv-none/log.labels.csv ${OUT}/back-${n}/log.labels.csv
                    "CSV labels -> ${c} HDF5 -> CSV")
endforeach()

# The lz4 file needs the plugin: without it (HDF5_PLUGIN_PATH at an empty directory) it is
# refused on one line naming the filter, which shows the data really are lz4-filtered.
execute_process(COMMAND ${CMAKE_COMMAND} -E env HDF5_PLUGIN_PATH=${OUT}/noplugins
                ${DTEACH} convert ${OUT}/sig-lz4.h5 -o ${OUT}/noplugin-lz4.csv
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE e)
string(REGEX MATCHALL "\n" lines "${e}")
list(LENGTH lines nl)
if(NOT rc EQUAL 2 OR NOT nl EQUAL 1 OR NOT e MATCHES "^dteach: error: .*lz4 filter.* not registered")
  message(FATAL_ERROR "reading lz4 without its plugin: exit ${rc}, ${nl} lines: ${e}")
endif()
dteach_absent(${OUT}/noplugin-lz4.csv ${OUT}/noplugin-lz4.labels.csv)

# zstd without its plugin (the empty plugin path, so the result does not depend on whether this
# machine has one): one line naming the option, the filter id and what to install; exit 2; no
# output and no temporary left, for a generator and for convert.
foreach(cmd "synth;signals;--seed;3;--duration;40" "convert;${src}")
  execute_process(COMMAND ${CMAKE_COMMAND} -E env HDF5_PLUGIN_PATH=${OUT}/noplugins
                  ${DTEACH} ${cmd} --compression zstd -o ${OUT}/zstd/z.h5
                  RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
  string(REGEX MATCHALL "\n" lines "${e}")
  list(LENGTH lines nl)
  if(NOT rc EQUAL 2 OR NOT nl EQUAL 1 OR NOT o STREQUAL ""
     OR NOT e MATCHES "^dteach: error: --compression = zstd: the HDF5 Zstandard filter plugin \\(filter id 32015\\) is not available[^\n]*install")
    message(FATAL_ERROR "${cmd} --compression zstd without the plugin: exit ${rc}, ${nl} lines: "
                        "${o}${e}")
  endif()
  file(GLOB left ${OUT}/zstd/*)
  if(left)
    message(FATAL_ERROR "${cmd} --compression zstd left: ${left}")
  endif()
endforeach()
file(REMOVE_RECURSE ${OUT})
