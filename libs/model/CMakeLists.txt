dteach_add_library(model SOURCES src/placeholder.cpp PUBLIC_DEPS dteach::core Eigen3::Eigen)
