find_package(ZLIB REQUIRED)  # gzip-compressed CSV logs (.csv.gz), read without unpacking

# libhdf5 through the library files FindHDF5 found, not its imported target: the installed package
# then needs no FindHDF5 (which requires the C language) in a consumer, only the same files.
# libdeflate (Debian's libdeflate-dev) decodes the deflate chunks of the reader's direct path
# (src/hdf5_direct.cpp) about twice as fast as zlib's inflate in HDF5's filter.
find_path(DTEACH_DEFLATE_INCLUDE libdeflate.h REQUIRED)
find_library(DTEACH_DEFLATE_LIBRARY deflate REQUIRED)
add_library(dteach_hdf5 INTERFACE)
set_target_properties(dteach_hdf5 PROPERTIES EXPORT_NAME hdf5)
target_link_libraries(dteach_hdf5 INTERFACE ${HDF5_C_LIBRARIES} ${DTEACH_DEFLATE_LIBRARY})
target_include_directories(dteach_hdf5 SYSTEM INTERFACE $<BUILD_INTERFACE:${HDF5_C_INCLUDE_DIRS}>
                           $<BUILD_INTERFACE:${DTEACH_DEFLATE_INCLUDE}>)
target_compile_definitions(dteach_hdf5 INTERFACE $<BUILD_INTERFACE:${HDF5_C_DEFINITIONS}>)
install(TARGETS dteach_hdf5 EXPORT dteach-log-targets)

# ROS 2 bags: MCAP chunk compression (lz4 frames, zstd) and the sqlite3 storage, Debian's
# libraries linked by their files (as libhdf5: a consumer needs no Find module for them).
find_path(DTEACH_LZ4_INCLUDE lz4frame.h REQUIRED)
find_library(DTEACH_LZ4_LIBRARY lz4 REQUIRED)
find_path(DTEACH_ZSTD_INCLUDE zstd.h REQUIRED)
find_library(DTEACH_ZSTD_LIBRARY zstd REQUIRED)
find_path(DTEACH_SQLITE3_INCLUDE sqlite3.h REQUIRED)
find_library(DTEACH_SQLITE3_LIBRARY sqlite3 REQUIRED)
add_library(dteach_bag_codecs INTERFACE)
set_target_properties(dteach_bag_codecs PROPERTIES EXPORT_NAME bag_codecs)
target_link_libraries(dteach_bag_codecs INTERFACE
  ${DTEACH_LZ4_LIBRARY} ${DTEACH_ZSTD_LIBRARY} ${DTEACH_SQLITE3_LIBRARY})
target_include_directories(dteach_bag_codecs SYSTEM INTERFACE
  $<BUILD_INTERFACE:${DTEACH_LZ4_INCLUDE}> $<BUILD_INTERFACE:${DTEACH_ZSTD_INCLUDE}>
  $<BUILD_INTERFACE:${DTEACH_SQLITE3_INCLUDE}>)
install(TARGETS dteach_bag_codecs EXPORT dteach-log-targets)

# The column presets (presets/*.yaml) compiled into the library as strings.
file(GLOB dteach_column_presets CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/presets/*.yaml)
add_custom_command(OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/presets.cpp
  COMMAND ${CMAKE_COMMAND} -DPRESET_DIR=${CMAKE_CURRENT_SOURCE_DIR}/presets
          -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/presets.cpp -P ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  DEPENDS ${dteach_column_presets} ${PROJECT_SOURCE_DIR}/cmake/embed_presets.cmake
  COMMENT "Embedding the column presets")

dteach_add_library(log
  SOURCES src/log.cpp src/source.cpp src/inspect.cpp src/convert.cpp
          src/hdf5_common.cpp src/hdf5_labels.cpp src/hdf5_reader.cpp src/hdf5_writer.cpp
          src/hdf5_chunks.cpp src/hdf5_options.cpp src/hdf5_direct.cpp
          src/csv_text.cpp src/csv_header.cpp src/csv_labels.cpp src/csv_reader.cpp src/csv_writer.cpp
          src/columns.cpp src/sanity.cpp ${CMAKE_CURRENT_BINARY_DIR}/presets.cpp
          src/cdr.cpp src/ros_messages.cpp src/mcap_records.cpp src/mcap_reader.cpp
          src/rosbag_sqlite.cpp src/bag_reader.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS dteach_hdf5 dteach_bag_codecs nlohmann_json::nlohmann_json ZLIB::ZLIB)
