dteach_add_test(core error DEPS dteach::core)
dteach_add_test(core atomic_file DEPS dteach::core)
dteach_add_test(core interrupt DEPS dteach::core)
