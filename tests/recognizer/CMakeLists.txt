dteach_add_test(recognizer recognizer DEPS dteach::recognizer dteach::scoring)
dteach_add_test(recognizer params DEPS dteach::recognizer)
dteach_add_test(recognizer param_sets DEPS dteach::recognizer)
dteach_add_test(recognizer property DEPS dteach::recognizer dteach::scoring)
dteach_add_test(recognizer report DEPS dteach::recognizer dteach::scoring nlohmann_json::nlohmann_json)
add_test(NAME recognizer.advisories_cli
  COMMAND ${CMAKE_COMMAND} -DDTEACH=$<TARGET_FILE:dteach> -DSRC=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/advisories_cli.cmake)
set_tests_properties(recognizer.advisories_cli PROPERTIES LABELS recognizer)
dteach_add_test(recognizer offset DEPS dteach::recognizer dteach::log)
dteach_add_test(recognizer block DEPS dteach::recognizer)
dteach_add_test(recognizer decay DEPS dteach::recognizer dteach::scoring)
# The per-row kernels (private headers): SSE2 forms against their portable fallbacks.
dteach_add_test(recognizer row DEPS dteach::recognizer)
target_include_directories(test_recognizer_row PRIVATE ${PROJECT_SOURCE_DIR}/libs/recognizer/src)
# The four-row AVX2 kernels (private headers) against the one-row forms, and DTEACH_SIMD.
dteach_add_test(recognizer avx2 DEPS dteach::recognizer)
target_include_directories(test_recognizer_avx2 PRIVATE ${PROJECT_SOURCE_DIR}/libs/recognizer/src)
# The block path with the SSE2 kernels, where the CPU would choose AVX2 (the plain runs above take
# the best form the CPU has): both forms must give step()'s events and state.
foreach(name block property avx2)
  add_test(NAME recognizer.${name}_sse2 COMMAND test_recognizer_${name})
  set_tests_properties(recognizer.${name}_sse2 PROPERTIES LABELS recognizer ENVIRONMENT DTEACH_SIMD=sse2)
endforeach()
