#pragma once
/// The KDL reference dynamics, for tests and benchmarks only (target dteach::model_kdl_reference,
/// tests/model/reference): Orocos KDL's solvers on a RobotModel's chain, one question per call.
/// The production engine is model::RecursiveDynamics (dteach/model/recursive.hpp), which
/// tests/model/recursive_test.cpp holds to this one to round-off; tests that need an independent
/// value of M, C dq, g, inverse dynamics, a position or a Jacobian take it from here.
#include <Eigen/Core>
#include <memory>

#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"

namespace dteach::model {

/// Preallocated KDL solver state for one thread. Dynamics calls do not allocate.
class Workspace {
 public:
  explicit Workspace(const RobotModel& model);  // the model must outlive the workspace
  Workspace(Workspace&&) noexcept;
  ~Workspace();

  /// g(q) [Nm]
  void gravity(const JointVector& q, JointVector& g);
  /// M(q) [kg m^2], symmetric positive definite
  void mass_matrix(const JointVector& q, Eigen::MatrixXd& m);
  /// C(q, dq) dq [Nm]
  void coriolis(const JointVector& q, const JointVector& dq, JointVector& c);
  /// C(q, dq) dq + g(q) in one RNE pass [Nm]
  void bias(const JointVector& q, const JointVector& dq, JointVector& h);
  /// M ddq + C dq + g [Nm]
  void inverse_dynamics(const JointVector& q, const JointVector& dq, const JointVector& ddq,
                        JointVector& tau);
  /// World position [m] of `point` [m] given in the frame of link `link` (index into link_names()).
  [[nodiscard]] Eigen::Vector3d position(const JointVector& q, int link,
                                         const Eigen::Vector3d& point);
  /// 6 x dof Jacobian of that point (rows: linear velocity [m/s], angular velocity [rad/s], base
  /// frame), so a force F at the point maps to joint torques J.topRows<3>().transpose() * F.
  void jacobian(const JointVector& q, int link, const Eigen::Vector3d& point, Eigen::MatrixXd& j);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dteach::model
