cmake_minimum_required(VERSION 3.25)
project(dteach VERSION 0.1.0 DESCRIPTION "Direct-teaching toolkit for torque-controlled cobots" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(DTEACH_BUILD_TESTS "Build the GoogleTest suites" ON)
option(DTEACH_BUILD_BENCH "Build the Google Benchmark programs" ON)
# Build time (scripts/test has a 15-minute budget on 2 cores): each library compiles as a few
# unity translation units, so their shared headers (Eigen, Ceres, yaml-cpp, HDF5) are parsed once
# per batch instead of once per file; the test programs share one precompiled header.
option(DTEACH_UNITY_BUILD "Compile each dteach library as unity batches" ON)
# ccache cannot reuse a compile that reads a precompiled header unless configured for it, so the
# PCH is off by default under a ccache launcher (the cache already saves more).
if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
  set(_dteach_pch_default OFF)
else()
  set(_dteach_pch_default ON)
endif()
option(DTEACH_PCH "Precompile the headers the test programs share" ${_dteach_pch_default})

include(GNUInstallDirs)
# Linking the ~70 test programs against Ceres, HDF5 and KDL took 60 CPU-s of a clean build with
# GNU ld; mold (scripts/setup installs it) or else lld does the same links in a fraction of it.
# Only the linker changes, never code generation. A machine with neither keeps the default linker.
set(DTEACH_LINKER "auto" CACHE STRING "Linker for -fuse-ld: auto (mold, else lld, else the default), default, or a name")
if(DTEACH_LINKER STREQUAL "auto")
  include(CheckLinkerFlag)
  foreach(ld mold lld)
    check_linker_flag(CXX "-fuse-ld=${ld}" DTEACH_HAVE_LD_${ld})
    if(DTEACH_HAVE_LD_${ld})
      add_link_options(-fuse-ld=${ld})
      break()
    endif()
  endforeach()
elseif(NOT DTEACH_LINKER STREQUAL "default" AND NOT DTEACH_LINKER STREQUAL "")
  # A named linker must work here, or configure stops saying so (not the first link, cryptically).
  include(CheckLinkerFlag)
  check_linker_flag(CXX "-fuse-ld=${DTEACH_LINKER}" DTEACH_HAVE_LD_CHOSEN_${DTEACH_LINKER})
  if(NOT DTEACH_HAVE_LD_CHOSEN_${DTEACH_LINKER})
    message(FATAL_ERROR "DTEACH_LINKER=${DTEACH_LINKER}: -fuse-ld=${DTEACH_LINKER} does not link "
                        "here (expected auto, default, or an installed linker such as mold or lld)")
  endif()
  add_link_options(-fuse-ld=${DTEACH_LINKER})
endif()
include(cmake/dteach.cmake)

# Sanitizers apply to every target of the build (libraries, tools, tests), unlike warnings: a
# sanitized library linked into an unsanitized test would miss the reports that matter.
set(DTEACH_SANITIZE "" CACHE STRING "Sanitizers for the whole build, e.g. address,undefined (empty: none)")
if(DTEACH_SANITIZE)
  add_compile_options(-fsanitize=${DTEACH_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${DTEACH_SANITIZE})
  # Eigen stops trusting glibc's 16-byte malloc alignment under __SANITIZE_ADDRESS__ and switches
  # to its offset "handmade" allocation, while Debian's Ceres (not sanitized) frees the same inline
  # Eigen objects with plain free(): ASan's bad-free in Ceres' covariance SVD. Keep the unsanitized
  # choice (ASan's malloc is 16-byte aligned too), so both sides agree.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
# libFuzzer binaries (tests/fuzz, clang only): every target gets coverage instrumentation.
option(DTEACH_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)
if(DTEACH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "DTEACH_FUZZ needs clang (libFuzzer); configure with CXX=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 1.10 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(orocos_kdl 1.5 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(Ceres 2.0 REQUIRED)

add_subdirectory(libs)
add_subdirectory(tools)
include(cmake/python.cmake)
if(DTEACH_PYTHON)
  add_subdirectory(python)
endif()

if(DTEACH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(DTEACH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# The shipped data under <prefix>/share/dteach, where an installed dteach finds it by a relative
# name (`--params calibration/paper-dcra.yaml` from any directory; tools/dteach data_dir()): the
# calibrations (recognizer parameter sets, the Panda URDF and model, controller and simulator
# gains, of which the built-in defaults are compiled) and the example scenarios.
install(DIRECTORY calibration/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dteach/calibration)
install(DIRECTORY datasets/scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/dteach/datasets/scenarios)

# Package config so other CMake projects can find_package(dteach [COMPONENTS ...]); each
# component's targets are exported by dteach_add_library.
include(CMakePackageConfigHelpers)
dteach_component_table(DTEACH_COMPONENT_TABLE)
configure_package_config_file(cmake/dteachConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/dteachConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dteach)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/dteachConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/dteachConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/dteachConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dteach)
