# Fuzz harnesses (docs/reliability.md). Each harness is built twice:
#  - replay_<name>: the harness with a main that runs it on the corpus in corpus/<name>/ (seeds and
#    every input that ever failed), an ordinary ctest case with any compiler;
#  - fuzz_<name>: the libFuzzer binary, when DTEACH_FUZZ is on (clang); scripts/fuzz runs them.
set(fuzz_deps_csv_log dteach::log)
set(fuzz_deps_labels dteach::log)
set(fuzz_deps_mcap_log dteach::log)
set(fuzz_deps_hdf5_log dteach::log dteach::behavior hdf5::hdf5)
set(fuzz_deps_hdf5_bytes dteach::log dteach::behavior)
set(fuzz_deps_yaml dteach::recognizer dteach::controller dteach::model dteach::sim)
set(fuzz_deps_urdf dteach::model)
set(fuzz_deps_recognizer dteach::recognizer)
set(fuzz_deps_behavior dteach::behavior)
# hdf5_bytes mutates raw file bytes, which reach libhdf5's own header parsers: replayed here, fuzzed
# only on request (docs/reliability.md); hdf5_log fuzzes structured files.
set(DTEACH_FUZZ_HARNESSES csv_log labels hdf5_log hdf5_bytes yaml urdf recognizer behavior mcap_log
    CACHE INTERNAL "")

foreach(h IN LISTS DTEACH_FUZZ_HARNESSES)
  add_executable(replay_${h} ${h}_fuzz.cpp replay_main.cpp)
  target_link_libraries(replay_${h} PRIVATE ${fuzz_deps_${h}})
  dteach_warnings(replay_${h})
  add_test(NAME fuzz.${h} COMMAND replay_${h} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${h})
  set_tests_properties(fuzz.${h} PROPERTIES LABELS fuzz)
  if(DTEACH_FUZZ)
    add_executable(fuzz_${h} ${h}_fuzz.cpp)
    target_link_libraries(fuzz_${h} PRIVATE ${fuzz_deps_${h}})
    target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The crafted HDF5 files of the allocation findings, made fresh by craft_hdf5 (HDF5 + zlib
# directly), then read by the harness within 256 MB and refused by the CLI on one line.
find_package(ZLIB REQUIRED)
add_executable(craft_hdf5 craft_hdf5.cpp)
target_link_libraries(craft_hdf5 PRIVATE hdf5::hdf5 ZLIB::ZLIB)
set(crafted ${CMAKE_CURRENT_BINARY_DIR}/crafted)
add_test(NAME fuzz.craft_hdf5 COMMAND craft_hdf5 ${crafted})
add_test(NAME fuzz.crafted_hdf5 COMMAND replay_hdf5_bytes ${crafted})
set_tests_properties(fuzz.crafted_hdf5 PROPERTIES ENVIRONMENT DTEACH_REPLAY_MAX_RSS_MB=256)
add_test(NAME fuzz.crafted_cli COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach>
         -DCRAFTED=${crafted} -P ${CMAKE_CURRENT_SOURCE_DIR}/crafted_cli.cmake)
set_tests_properties(fuzz.craft_hdf5 PROPERTIES FIXTURES_SETUP crafted_hdf5 LABELS fuzz)
set_tests_properties(fuzz.crafted_hdf5 fuzz.crafted_cli PROPERTIES FIXTURES_REQUIRED crafted_hdf5
                     LABELS fuzz)
