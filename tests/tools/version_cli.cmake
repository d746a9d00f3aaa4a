# `dteach --version` names the tree the binary was built from: the project version and, in a git
# checkout, `git describe --always --dirty --tags` of it now (ctest runs after the build; before,
# the describe was taken when CMake configured, so every later commit kept the old one). Without
# a checkout, the project version alone.
execute_process(COMMAND ${DTEACH} --version RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT err STREQUAL "")
  message(FATAL_ERROR "dteach --version: exit ${rc}, stderr '${err}'")
endif()
set(want "dteach ${VERSION}")
# The git the build used (GIT, from CMake's cache), the way version.cmake asks it; one that
# refuses the checkout gives no describe there either.
if(GIT AND EXISTS ${SRC}/.git)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env GIT_OPTIONAL_LOCKS=0
                          ${GIT} describe --always --dirty --tags
                  WORKING_DIRECTORY ${SRC} OUTPUT_VARIABLE describe
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
  if(NOT failed AND describe)
    string(APPEND want " (${describe})")
  endif()
endif()
if(NOT out STREQUAL "${want}\n")
  message(FATAL_ERROR "dteach --version printed '${out}', want '${want}' (rebuild after a commit "
                      "or an edit: the describe is taken at build time)")
endif()
