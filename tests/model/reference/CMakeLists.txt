# The KDL reference dynamics (model::Workspace: Orocos KDL's solvers on a RobotModel's chain), for
# tests and benchmarks only: the production engine is model::RecursiveDynamics, and every test
# that needs an independent value of M, C dq, g, inverse dynamics or a Jacobian takes it from
# here. Defined under tests/ so that no production library can link it; bench/ adds this
# directory itself when the tests are not built. KDL comes with dteach::model (RobotModel::chain()
# is a KDL::Chain).
add_library(dteach_model_kdl_reference STATIC kdl_workspace.cpp)
add_library(dteach::model_kdl_reference ALIAS dteach_model_kdl_reference)
target_include_directories(dteach_model_kdl_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dteach_model_kdl_reference PUBLIC dteach::model)
dteach_warnings(dteach_model_kdl_reference)
