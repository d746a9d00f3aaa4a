# Install dteach into a scratch prefix, then configure, build and run a consumer against it.
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
set(consumer_build ${CMAKE_CURRENT_BINARY_DIR}/consumer-build)
# Sanitized libraries need the sanitizer runtime in whatever links them.
set(consumer_sanitize "")
if(DTEACH_SANITIZE)
  set(consumer_sanitize -DCMAKE_CXX_FLAGS=-fsanitize=${DTEACH_SANITIZE}
      -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${DTEACH_SANITIZE})
endif()
add_test(NAME package.install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
add_test(NAME package.find_package
  COMMAND ${CMAKE_COMMAND} -E env CMAKE_PREFIX_PATH=${prefix}
          ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${consumer_build}
          --build-generator ${CMAKE_GENERATOR} --build-options -DCMAKE_BUILD_TYPE=Release
          -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER} ${consumer_sanitize}
          --test-command ${consumer_build}/consumer)
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP dteach_installed LABELS package)
set_tests_properties(package.find_package PROPERTIES FIXTURES_REQUIRED dteach_installed LABELS package)
