#pragma once
/// The rigid-body dynamics of a serial chain as a linear function of the links' inertial
/// parameters: tau = Y(q, dq, ddq) pi (docs/identification.md, "Regressor").
///
/// pi stacks, for every moving link i (RobotModel::link_names(), base first), the ten standard
/// parameters in link frame i:
///   [m, m cx, m cy, m cz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]
/// with m [kg], m c [kg m] (first moment) and I [kg m^2] the inertia about the link frame's
/// origin (not the CoM). The regressor comes from the Newton-Euler recursion written in those
/// parameters (our own code; KDL has no regressor), with the same gravity as the model.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {

inline constexpr int kLinkParams = 10;
using LinkParams = Eigen::Matrix<double, kLinkParams, 1>;

/// Names of the ten per-link parameters, in order ("m", "mcx", "mcy", "mcz", "Ixx", ...).
[[nodiscard]] const std::array<const char*, kLinkParams>& link_param_names() noexcept;

/// Standard parameters of a link (inertia about the CoM is shifted to the link origin).
[[nodiscard]] LinkParams to_params(const model::LinkInertial& link) noexcept;
/// Back to mass, CoM and inertia about the CoM (mass must be > 0).
[[nodiscard]] model::LinkInertial from_params(const LinkParams& p, const std::string& name);
/// All links' parameters of a model, 10 dof entries.
[[nodiscard]] Eigen::VectorXd model_params(const model::RobotModel& m);

/// Evaluates Y(q, dq, ddq) (dof x 10 dof). Allocation-free after construction; one per thread.
class Regressor {
 public:
  explicit Regressor(const model::RobotModel& m);
  [[nodiscard]] int dof() const noexcept { return n_; }
  [[nodiscard]] int params() const noexcept { return kLinkParams * n_; }
  /// Writes Y into rows [0, dof) of `y` (dof x params, resized by the caller). q [rad],
  /// dq [rad/s], ddq [rad/s^2], each dof entries (unchecked: the caller owns the sizes).
  void compute(const double* q, const double* dq, const double* ddq,
               Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
                   y) noexcept;

 private:
  int n_;
  Eigen::Vector3d a0_;  // base acceleration = -gravity (the gravity trick)
  std::vector<Eigen::Vector3d> axis_parent_, axis_child_, origin_;
  std::vector<Eigen::Matrix3d> r0_;
  // Scratch.
  std::vector<Eigen::Matrix3d> r_;
  std::vector<Eigen::Vector3d> w_, dw_, a_;
};

}  // namespace dteach::identification
