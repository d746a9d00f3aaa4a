add_subdirectory(core)
add_subdirectory(log)
add_subdirectory(recognizer)
add_subdirectory(scoring)
add_subdirectory(model)
add_subdirectory(sim)
add_subdirectory(controller)
add_subdirectory(estimator)
add_subdirectory(behavior)
add_subdirectory(tuning)
add_subdirectory(identification)
add_subdirectory(report)
add_subdirectory(regression)
add_subdirectory(package)
add_subdirectory(fuzz)
if(DTEACH_PYTHON)
  add_subdirectory(python)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tools/CMakeLists.txt)
  add_subdirectory(tools)
endif()

# The readers-and-recognizer subset (target `readers_tests`, ctest regex in readers-tests.regex of
# the build directory): the unit tests of core, the log readers and the recognizer, and the fuzz
# regression corpus, none of which needs the dteach binary. `scripts/test --sanitize --readers`
# builds and runs only these, which keeps the sanitizer run short enough for CI (.ci/run).
set(readers_tests core.error core.atomic_file core.interrupt core.random core.sha256
    core.validate core.yaml core.number
    log.model log.hdf5_reader log.hdf5_writer log.hdf5_labels log.csv_reader log.csv_header
    log.csv_labels log.csv_writer log.inspect log.csv_memory log.convert log.columns log.csv_mapped
    log.sanity log.sidecar log.hdf5_direct
    recognizer.recognizer recognizer.params recognizer.property recognizer.report
    fuzz.craft_hdf5 fuzz.crafted_hdf5)
foreach(h IN LISTS DTEACH_FUZZ_HARNESSES)
  list(APPEND readers_tests fuzz.${h})
endforeach()
add_custom_target(readers_tests)
set(readers_regex "")
set(sep "")
foreach(t IN LISTS readers_tests)
  # The executable behind the test: test_<component>_<name>, or tests/fuzz's replay_<harness>
  # and craft_hdf5.
  string(REPLACE "." "_" exe ${t})
  if(t STREQUAL "fuzz.crafted_hdf5")
    set(exe replay_hdf5_bytes)
  elseif(t STREQUAL "fuzz.craft_hdf5")
    set(exe craft_hdf5)
  elseif(t MATCHES "^fuzz\\.(.+)$")
    set(exe replay_${CMAKE_MATCH_1})
  else()
    set(exe test_${exe})
  endif()
  add_dependencies(readers_tests ${exe})
  string(REPLACE "." "\\." escaped ${t})
  string(APPEND readers_regex "${sep}${escaped}")
  set(sep "|")
endforeach()
file(WRITE ${CMAKE_BINARY_DIR}/readers-tests.regex "^(${readers_regex})$\n")
