dteach_add_library(controller SOURCES src/placeholder.cpp PUBLIC_DEPS dteach::core)
