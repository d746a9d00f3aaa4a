# Helpers shared by every component, test and benchmark.

# Warnings are scoped to our own targets, never global flags.
function(dteach_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
    # GCC 12 reports false -Wrestrict positives inside libstdc++ string concatenation.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endfunction()

# The package each external target comes from, as find_package/find_dependency arguments: the
# installed config (cmake/dteachConfig.cmake.in) finds for a component exactly the packages its
# libraries link, so a consumer of dteach::recognizer needs neither Ceres nor HDF5.
set(DTEACH_PACKAGE_Eigen3__Eigen "Eigen3 3.4 NO_MODULE")
set(DTEACH_PACKAGE_yaml_cpp "yaml-cpp")
set(DTEACH_PACKAGE_nlohmann_json__nlohmann_json "nlohmann_json 3.10")
set(DTEACH_PACKAGE_ZLIB__ZLIB "ZLIB")
set(DTEACH_PACKAGE_urdfdom__urdfdom_model "urdfdom")
set(DTEACH_PACKAGE_Ceres__ceres "Ceres 2.0")
set(DTEACH_PACKAGE_orocos_kdl "orocos_kdl 1.5")

# dteach_add_library(<component> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Defines target dteach_<component> with alias and export name dteach::<component>, installed
# with its own export set (dteach-<component>-targets.cmake) and recorded as a component of the
# package: the dteach components it links and the packages of its external dependencies.
# Components must be added in dependency order.
function(dteach_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target dteach_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(dteach::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME dteach_${name}
    POSITION_INDEPENDENT_CODE ON UNITY_BUILD ${DTEACH_UNITY_BUILD})
  # In a unity batch a pimpl struct of one file sees another file's anonymous-namespace types:
  # GCC's -Wsubobject-linkage then warns about what is, file by file, private.
  if(DTEACH_UNITY_BUILD)
    target_compile_options(${target} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-Wno-subobject-linkage>)
  endif()
  # Generated sources (embedded presets, assets, parameters) stay on their own: they are mostly
  # string data, and they restate declarations of the files that read them.
  foreach(src IN LISTS ARG_SOURCES)
    string(FIND "${src}" "${CMAKE_CURRENT_BINARY_DIR}/" at)
    if(at EQUAL 0)
      set_source_files_properties(${src} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
    endif()
  endforeach()
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_features(${target} PUBLIC cxx_std_20)
  dteach_warnings(${target})
  install(TARGETS ${target} EXPORT dteach-${name}-targets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(EXPORT dteach-${name}-targets NAMESPACE dteach::
    DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/dteach)
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  # Static libraries pass their private dependencies on to whoever links them: both count.
  set(components)
  set(packages)
  foreach(dep IN LISTS ARG_PUBLIC_DEPS ARG_PRIVATE_DEPS)
    string(MAKE_C_IDENTIFIER "${dep}" id)
    if(dep MATCHES "^dteach::(.+)$")
      list(APPEND components ${CMAKE_MATCH_1})
    elseif(DEFINED DTEACH_PACKAGE_${id})
      list(APPEND packages "${DTEACH_PACKAGE_${id}}")
    elseif(NOT dep MATCHES "^dteach_")
      message(FATAL_ERROR "dteach_add_library(${name}): no package known for '${dep}'; add "
                          "DTEACH_PACKAGE_${id} to cmake/dteach.cmake")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES packages)
  list(JOIN packages "|" packages)
  set_property(GLOBAL APPEND PROPERTY DTEACH_COMPONENTS ${name})
  set_property(GLOBAL PROPERTY DTEACH_COMPONENT_LINKS_${name} "${components}")
  set_property(GLOBAL PROPERTY DTEACH_COMPONENT_PACKAGES_${name} "${packages}")
endfunction()

# The component table of the installed config: for each component (in dependency order) the
# components it links and the packages it needs.
function(dteach_component_table out)
  get_property(components GLOBAL PROPERTY DTEACH_COMPONENTS)
  set(table "set(_dteach_components \"${components}\")\n")
  foreach(c IN LISTS components)
    get_property(links GLOBAL PROPERTY DTEACH_COMPONENT_LINKS_${c})
    get_property(packages GLOBAL PROPERTY DTEACH_COMPONENT_PACKAGES_${c})
    string(APPEND table "set(_dteach_${c}_links \"${links}\")\n")
    string(APPEND table "set(_dteach_${c}_packages \"${packages}\")\n")
  endforeach()
  set(${out} "${table}" PARENT_SCOPE)
endfunction()

# The headers most test programs parse (GoogleTest, Eigen, the standard library), compiled once
# into a precompiled header that every test reuses (dteach_add_test). The owner is an object
# library compiled with the tests' own flags, since GCC accepts a PCH only under the options it was
# made with.
function(dteach_test_pch)
  if(NOT DTEACH_PCH OR TARGET dteach_test_pch)
    return()
  endif()
  add_library(dteach_test_pch OBJECT ${PROJECT_SOURCE_DIR}/tests/common/pch.cpp)
  target_link_libraries(dteach_test_pch PRIVATE Eigen3::Eigen GTest::gtest)
  dteach_warnings(dteach_test_pch)
  dteach_test_opt(dteach_test_pch)
  target_compile_definitions(dteach_test_pch PRIVATE DTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_features(dteach_test_pch PRIVATE cxx_std_20)
  target_precompile_headers(dteach_test_pch PRIVATE
    <gtest/gtest.h> <Eigen/Core>
    <algorithm> <array> <cmath> <cstdint> <cstdio> <cstdlib> <filesystem> <fstream> <functional>
    <limits> <map> <numbers> <random> <set> <sstream> <string> <vector>)
endfunction()

# The test programs' own code (GoogleTest's macro expansions, fixtures, reference computations)
# compiles at -O1 in Release: -O3 spent a third of a test file's compile time on optimising code
# that runs once. The libraries keep their -O3; on x86-64 (SSE2, no FMA contraction under
# -std=c++20) the optimisation level does not change floating-point results, so an inline library
# function instantiated in a test computes the same bits either way. The PCH is made with the same
# option, since GCC accepts a PCH only under the options it was made with.
set(DTEACH_TEST_OPT "-O1" CACHE STRING "Optimisation option of the test programs' own code in Release (empty: the build type's)")
function(dteach_test_opt target)
  if(DTEACH_TEST_OPT)
    # "-O1 -g" is two options, not one.
    separate_arguments(opts UNIX_COMMAND "${DTEACH_TEST_OPT}")
    foreach(opt IN LISTS opts)
      target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:${opt}>)
    endforeach()
  endif()
endfunction()

# dteach_add_test(<component> <name> [DEPS ...]): tests/<component>/<name>_test.cpp, one binary each.
function(dteach_add_test component name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(target test_${component}_${name})
  add_executable(${target} ${name}_test.cpp)
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  dteach_warnings(${target})
  dteach_test_opt(${target})
  target_compile_definitions(${target} PRIVATE DTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(DTEACH_PCH)
    dteach_test_pch()
    target_precompile_headers(${target} REUSE_FROM dteach_test_pch)
  endif()
  add_test(NAME ${component}.${name} COMMAND ${target})
  set_tests_properties(${component}.${name} PROPERTIES LABELS ${component})
endfunction()
