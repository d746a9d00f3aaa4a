# Install dteach into a scratch prefix, then configure, build and run C++-only consumers against
# it: one of the recognizer alone (finding none of Ceres, HDF5, KDL), one of the simulator (a
# partial set: sim and what it links, no Ceres), one of everything.
set(prefix ${CMAKE_CURRENT_BINARY_DIR}/prefix)
# Sanitized libraries need the sanitizer runtime in whatever links them.
set(consumer_sanitize "")
if(DTEACH_SANITIZE)
  set(consumer_sanitize -DCMAKE_CXX_FLAGS=-fsanitize=${DTEACH_SANITIZE}
      -DCMAKE_EXE_LINKER_FLAGS=-fsanitize=${DTEACH_SANITIZE})
endif()
add_test(NAME package.install
  COMMAND ${CMAKE_COMMAND} --install ${PROJECT_BINARY_DIR} --prefix ${prefix})
set_tests_properties(package.install PROPERTIES FIXTURES_SETUP dteach_installed LABELS package)
foreach(consumer recognizer_only sim_only everything)
  set(consumer_build ${CMAKE_CURRENT_BINARY_DIR}/${consumer}-build)
  add_test(NAME package.${consumer}
    COMMAND ${CMAKE_COMMAND} -E env CMAKE_PREFIX_PATH=${prefix}
            ${CMAKE_CTEST_COMMAND} --build-and-test ${CMAKE_CURRENT_SOURCE_DIR}/${consumer}
            ${consumer_build} --build-generator ${CMAKE_GENERATOR}
            --build-options -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${CMAKE_CXX_COMPILER}
            ${consumer_sanitize} --test-command ${consumer_build}/consumer)
  set_tests_properties(package.${consumer} PROPERTIES FIXTURES_REQUIRED dteach_installed
                       LABELS package)
endforeach()
# The installed binary, moved to another prefix and run from another directory, finds the
# shipped calibrations and scenarios under share/dteach and writes what the build tree writes.
add_test(NAME package.installed_cli
  COMMAND ${CMAKE_COMMAND} -DBUILD=${PROJECT_BINARY_DIR} -DDTEACH=$<TARGET_FILE:dteach>
          -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/installed_cli
          -P ${CMAKE_CURRENT_SOURCE_DIR}/installed_cli.cmake)
set_tests_properties(package.installed_cli PROPERTIES LABELS package)
