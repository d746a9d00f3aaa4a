# Scores datasets/ci with every calibration listed in datasets/baselines.yaml (ctest -L regression).
dteach_add_test(regression regression DEPS dteach::scoring yaml-cpp)
# baselines.yaml is read when the test runs, so editing it needs no re-configure.
set_tests_properties(regression.regression PROPERTIES TIMEOUT 600)
