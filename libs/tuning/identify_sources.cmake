# Identification of dynamic parameters (docs/identification.md): regressor, signal conditioning,
# Ceres problems, excitation design.
list(APPEND DTEACH_IDENTIFY_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/identify_data.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/regressor.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/filter.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/excitation.cpp)
