# The cascade variable-stiffness controller needs no robot model (g and tau_f are inputs); YAML for
# its calibration section. The Panda gains are compiled in from calibration/panda-controller.yaml.
set(_panda_yaml ${PROJECT_SOURCE_DIR}/calibration/panda-controller.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_panda_yaml})
file(READ ${_panda_yaml} DTEACH_PANDA_CONTROLLER_YAML)
string(FIND "${DTEACH_PANDA_CONTROLLER_YAML}" ")dteach_yaml\"" _hit)
if(NOT _hit EQUAL -1)
  message(FATAL_ERROR "${_panda_yaml}: contains the raw-string delimiter ')dteach_yaml\"'")
endif()
configure_file(src/panda_params.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/panda_params.cpp @ONLY)

dteach_add_library(controller
  SOURCES src/controller.cpp src/params_io.cpp ${CMAKE_CURRENT_BINARY_DIR}/panda_params.cpp
  PUBLIC_DEPS dteach::core
  PRIVATE_DEPS yaml-cpp)
