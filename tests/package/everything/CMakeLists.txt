# A downstream project using every component of an installed dteach through find_package(dteach)
# without COMPONENTS, in a C++-only project.
cmake_minimum_required(VERSION 3.25)
project(dteach_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(dteach REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dteach::recognizer dteach::model dteach::log
  dteach::scoring dteach::sim dteach::tuning dteach::identification)
