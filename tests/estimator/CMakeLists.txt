dteach_add_test(estimator estimator DEPS dteach::estimator dteach::model_kdl_reference)
dteach_add_test(estimator estimate_log DEPS dteach::estimator dteach::model_kdl_reference)
