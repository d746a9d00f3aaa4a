dteach_add_test(estimator estimator DEPS dteach::estimator)
dteach_add_test(estimator estimate_log DEPS dteach::estimator)
