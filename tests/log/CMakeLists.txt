dteach_add_test(log model DEPS dteach::log)
dteach_add_test(log hdf5_reader DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_writer DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_labels DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_compression DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_direct DEPS dteach::log hdf5::hdf5)
target_include_directories(test_log_hdf5_direct PRIVATE ${PROJECT_SOURCE_DIR}/libs/log/src)
find_package(ZLIB REQUIRED)  # the CSV reader's tests gzip logs as a user would
dteach_add_test(log csv_reader DEPS dteach::log ZLIB::ZLIB)
dteach_add_test(log csv_header DEPS dteach::log)
dteach_add_test(log csv_labels DEPS dteach::log)
dteach_add_test(log csv_writer DEPS dteach::log)
dteach_add_test(log inspect DEPS dteach::log)
dteach_add_test(log csv_memory DEPS dteach::log)
dteach_add_test(log convert DEPS dteach::log)
# Messages from hostile file content: shortened, escaped, one line.
add_test(NAME log.messages COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/messages.sh $<TARGET_FILE:dteach>)
set_tests_properties(log.messages PROPERTIES LABELS log)
# Logs cut at any byte: exit 0 or one located line, never a crash.
add_test(NAME log.truncated COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/truncated.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(log.truncated PROPERTIES LABELS log)
dteach_add_test(log columns DEPS dteach::log)
dteach_add_test(log sanity DEPS dteach::log)
dteach_add_test(log csv_mapped DEPS dteach::log)
dteach_add_test(log sidecar DEPS dteach::log)
# Logs in libfranka / franka_ros / JointState / hand-written layouts, written by Python's csv
# module: same events as the native log, unit mistakes refused (docs/formats.md "Column maps").
add_test(NAME log.foreign_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_cli.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR})
set_tests_properties(log.foreign_cli PROPERTIES LABELS log)
# ROS 2 bags (docs/formats.md "ROS 2 bags"): fixtures written at test time by independent writers
# (tests/log/rosbag: @mcap/core + @foxglove/cdr from scripts/npm, Python's sqlite3) into the build
# tree; the unit tests find them through DTEACH_ROSBAG_FIXTURES.
set(rosbag_fixtures ${CMAKE_CURRENT_BINARY_DIR}/rosbag)
add_test(NAME log.rosbag_fixtures COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rosbag/fixtures.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR} ${rosbag_fixtures})
set_tests_properties(log.rosbag_fixtures PROPERTIES FIXTURES_SETUP rosbag LABELS log)
foreach(unit cdr mcap bag)
  dteach_add_test(log ${unit} DEPS dteach::log)
  target_include_directories(test_log_${unit} PRIVATE ${PROJECT_SOURCE_DIR}/libs/log/src)
  set_tests_properties(log.${unit} PROPERTIES FIXTURES_REQUIRED rosbag
                       ENVIRONMENT DTEACH_ROSBAG_FIXTURES=${rosbag_fixtures})
endforeach()
# The same session as CSV, HDF5, every MCAP variant and sqlite3: identical events from recognize
# and score; the README example; each malformed bag refused on one line (or read to its cut).
add_test(NAME log.rosbag_cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rosbag_cli.sh
         $<TARGET_FILE:dteach> ${rosbag_fixtures})
set_tests_properties(log.rosbag_cli PROPERTIES FIXTURES_REQUIRED rosbag LABELS log)
# A bag of a few hundred MB converts in bounded memory (peak RSS of dteach convert).
add_test(NAME log.rosbag_large COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rosbag_large.sh
         $<TARGET_FILE:dteach> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/rosbag_large)
set_tests_properties(log.rosbag_large PROPERTIES LABELS log)
