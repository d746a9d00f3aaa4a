# The Python module's pytest suite, run with the interpreter the module was built for and the
# build tree's package on PYTHONPATH (docs/python.md). DTEACH_CLI is the dteach binary the tests
# compare against; DTEACH_BUILD_DIR lets the install test run `cmake --install`.
add_test(NAME python.pytest
  COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
          DTEACH_CLI=$<TARGET_FILE:dteach> DTEACH_BUILD_DIR=${PROJECT_BINARY_DIR}
          DTEACH_CMAKE=${CMAKE_COMMAND} PYTHONDONTWRITEBYTECODE=1
          ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.pytest PROPERTIES LABELS python WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
