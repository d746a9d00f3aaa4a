# A downstream project: proves that an installed dteach is usable through find_package(dteach).
cmake_minimum_required(VERSION 3.25)
project(dteach_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(dteach REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dteach::recognizer dteach::model)
