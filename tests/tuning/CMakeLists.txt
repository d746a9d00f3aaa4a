# Recognizer tuning (tune_tests.cmake) and identification (identify_tests.cmake).
include(${CMAKE_CURRENT_SOURCE_DIR}/tune_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/identify_tests.cmake)
