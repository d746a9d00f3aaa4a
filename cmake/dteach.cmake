# Helpers shared by every component, test and benchmark.

# Warnings are scoped to our own targets, never global flags.
function(dteach_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
    # GCC 12 reports false -Wrestrict positives inside libstdc++ string concatenation.
    $<$<CXX_COMPILER_ID:GNU>:-Wno-restrict>)
endfunction()

# dteach_add_library(<component> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Defines target dteach_<component> with alias and export name dteach::<component>.
function(dteach_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target dteach_${name})
  add_library(${target} ${ARG_SOURCES})
  add_library(dteach::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME dteach_${name}
    POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_features(${target} PUBLIC cxx_std_20)
  dteach_warnings(${target})
  install(TARGETS ${target} EXPORT dteachTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endfunction()

# dteach_add_test(<component> <name> [DEPS ...]): tests/<component>/<name>_test.cpp, one binary each.
function(dteach_add_test component name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(target test_${component}_${name})
  add_executable(${target} ${name}_test.cpp)
  target_link_libraries(${target} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  dteach_warnings(${target})
  target_compile_definitions(${target} PRIVATE DTEACH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME ${component}.${name} COMMAND ${target})
  set_tests_properties(${component}.${name} PROPERTIES LABELS ${component})
endfunction()
