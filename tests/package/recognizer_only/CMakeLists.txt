# A consumer of the recognizer alone, in a C++-only project: find_package(dteach COMPONENTS
# recognizer) must configure without the C language and find none of the packages the other
# components need (Ceres, HDF5, KDL, urdfdom).
cmake_minimum_required(VERSION 3.25)
project(dteach_recognizer_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(dteach REQUIRED COMPONENTS recognizer)
foreach(pkg Ceres HDF5 orocos_kdl urdfdom ZLIB)
  if(${pkg}_FOUND)
    message(FATAL_ERROR "find_package(dteach COMPONENTS recognizer) found ${pkg}, which the "
                        "recognizer does not need")
  endif()
endforeach()
foreach(target dteach::log dteach::model dteach::tuning dteach::sim)
  if(TARGET ${target})
    message(FATAL_ERROR "find_package(dteach COMPONENTS recognizer) imported ${target}")
  endif()
endforeach()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dteach::recognizer)
