list(APPEND DTEACH_TUNE_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune_episodes.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune_surrogate.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune_search.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune_report.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/src/tune_hash.cpp)
