dteach_add_test(log model DEPS dteach::log)
dteach_add_test(log hdf5_reader DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_writer DEPS dteach::log hdf5::hdf5)
dteach_add_test(log hdf5_labels DEPS dteach::log hdf5::hdf5)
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
