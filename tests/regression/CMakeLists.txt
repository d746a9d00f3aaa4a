# Scores every calibration listed in datasets/baselines.yaml on its dataset (datasets/ci/ and the
# held-out datasets/signals-heldout/; ctest -L regression).
dteach_add_test(regression regression DEPS dteach::scoring yaml-cpp)
# baselines.yaml is read when the test runs, so editing it needs no re-configure.
set_tests_properties(regression.regression PROPERTIES TIMEOUT 600)
