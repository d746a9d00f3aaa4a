dteach_add_test(model calibration DEPS dteach::model)
dteach_add_test(model model DEPS dteach::model)
dteach_add_test(model dynamics DEPS dteach::model)
dteach_add_test(model alloc DEPS dteach::model)
