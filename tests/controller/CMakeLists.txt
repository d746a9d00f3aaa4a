dteach_add_test(controller controller DEPS dteach::controller dteach::model dteach::model_kdl_reference)
