find_package(ZLIB REQUIRED)  # gzip-compressed CSV logs (.csv.gz), read without unpacking
dteach_add_library(log
  SOURCES src/log.cpp src/hdf5_io.cpp src/csv_io.cpp src/source.cpp src/inspect.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS hdf5::hdf5 nlohmann_json::nlohmann_json ZLIB::ZLIB)
