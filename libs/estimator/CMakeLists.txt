dteach_add_library(estimator SOURCES src/placeholder.cpp PUBLIC_DEPS dteach::model dteach::log)
