dteach_add_test(estimator estimator DEPS dteach::estimator)
