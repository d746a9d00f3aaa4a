dteach_add_test(sim signals DEPS dteach::sim)
