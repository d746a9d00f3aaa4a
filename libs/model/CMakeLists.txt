# Robot model: URDF (urdfdom) -> Orocos KDL chain, joint calibration YAML, recursive dynamics.
# (The KDL solvers' Workspace is the tests' reference: tests/model/reference.)

# Embed the default Panda files (calibration/panda.urdf, calibration/panda.yaml) as raw string
# literals, so RobotModel::panda() works without any file at run time. CMAKE_CONFIGURE_DEPENDS
# re-runs the configure step (and so regenerates the source) whenever either file changes.
set(DTEACH_EMBED_URDF ${PROJECT_SOURCE_DIR}/calibration/panda.urdf)
set(DTEACH_EMBED_YAML ${PROJECT_SOURCE_DIR}/calibration/panda.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DTEACH_EMBED_URDF} ${DTEACH_EMBED_YAML})
file(READ ${DTEACH_EMBED_URDF} DTEACH_PANDA_URDF)
file(READ ${DTEACH_EMBED_YAML} DTEACH_PANDA_YAML)
foreach(text DTEACH_PANDA_URDF DTEACH_PANDA_YAML)
  string(FIND "${${text}}" ")dteach_embedded\"" hit)
  if(NOT hit EQUAL -1)
    message(FATAL_ERROR "${text}: the file contains the raw-string delimiter ')dteach_embedded\"'")
  endif()
endforeach()
configure_file(src/embedded.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded.cpp @ONLY)

dteach_add_library(model
  SOURCES src/calibration.cpp src/load.cpp src/payload.cpp src/recursive.cpp src/robot_model.cpp
          ${CMAKE_CURRENT_BINARY_DIR}/embedded.cpp
  PUBLIC_DEPS dteach::core Eigen3::Eigen ${orocos_kdl_LIBRARIES}
  PRIVATE_DEPS yaml-cpp urdfdom::urdfdom_model)
target_include_directories(dteach_model PRIVATE src)

# KDL is part of the public interface (RobotModel::chain() returns a KDL::Chain), so users link it
# too (PUBLIC_DEPS above; the installed config finds the orocos_kdl package for the model
# component). Debian's orocos_kdl defines no imported target, only the plain library name
# (orocos-kdl), which install(EXPORT) writes as-is; its include directories are only wrapped for
# the build tree (installed consumers find KDL in the system include path and Eigen through
# dteach::core). SYSTEM: KDL headers are not warning-clean under our flags.
foreach(dir IN LISTS orocos_kdl_INCLUDE_DIRS)
  target_include_directories(dteach_model SYSTEM PUBLIC $<BUILD_INTERFACE:${dir}>)
endforeach()
