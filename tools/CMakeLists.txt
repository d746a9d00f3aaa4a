add_subdirectory(dteach)
