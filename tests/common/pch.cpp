// The owner of the test programs' precompiled header (dteach_test_pch in cmake/dteach.cmake):
// CMake compiles the header list given there; this file only gives the object library a source.
