#pragma once
/// The dynamics engine of a RobotModel's chain: M(q), C(q, dq) dq, g(q), inverse dynamics, point
/// positions and Jacobians (every production caller; the simulator's 1 kHz loop).
///
/// It computes the link poses once per state and derives everything from them: C dq + g by
/// Newton-Euler, M by the composite-rigid-body algorithm (both in link coordinates), point
/// positions and Jacobians from the cached world frames; so a flexible-joint step that needs M,
/// C dq + g and a Jacobian per contact pays one pose pass, where KDL's solvers recompute the poses
/// for each question. It reads the chain, axes and inertias of the model it is built from and is
/// checked against Orocos KDL (the tests' reference model::Workspace, tests/model/reference) to
/// round-off at random states (tests/model/recursive_test.cpp).
///
/// Calls do not allocate once the outputs have the model's size; sizes are checked (InputError).
/// One object per thread: the cached frames are mutable state.
#include <Eigen/Core>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"

namespace dteach::model {

class RecursiveDynamics {
 public:
  /// Copies what it needs from the model (it need not outlive this object). Error if a segment
  /// of the chain is not a revolute joint about an axis through its tip frame's origin (every
  /// chain RobotModel builds is).
  explicit RecursiveDynamics(const RobotModel& model);

  [[nodiscard]] int dof() const noexcept { return static_cast<int>(links_.size()); }

  /// M(q) [kg m^2] and h = C(q, dq) dq + g(q) [Nm] (C dq only when with_gravity is false), from one
  /// forward-kinematics pass; leaves the link frames at q for the point queries.
  void mass_and_bias(const JointVector& q, const JointVector& dq, Eigen::MatrixXd& m,
                     JointVector& h, bool with_gravity = true);
  /// M(q) alone [kg m^2] (composite rigid bodies); leaves the link frames at q.
  void mass_matrix(const JointVector& q, Eigen::MatrixXd& m);
  /// M ddq + C dq + g [Nm] (Newton-Euler); leaves the link frames at q.
  void inverse_dynamics(const JointVector& q, const JointVector& dq, const JointVector& ddq,
                        JointVector& tau);
  /// g(q) [Nm] (gravity-only Newton-Euler). Leaves the cached frames alone, so it may run between
  /// a kinematics() and the point queries that use it.
  void gravity(const JointVector& q, JointVector& g);
  /// C(q, dq) dq [Nm] (Newton-Euler without gravity); leaves the link frames at q.
  void coriolis(const JointVector& q, const JointVector& dq, JointVector& c);
  /// C(q, dq) dq + g(q) [Nm] in one Newton-Euler pass; leaves the link frames at q.
  void bias(const JointVector& q, const JointVector& dq, JointVector& h);
  /// Link frames at q for the point queries, without dynamics.
  void kinematics(const JointVector& q);

  /// World position [m] of `point` [m, frame of link `link`] at q (a kinematics pass: leaves the
  /// link frames at q).
  [[nodiscard]] Eigen::Vector3d position(const JointVector& q, int link,
                                         const Eigen::Vector3d& point);
  /// 6 x dof Jacobian of that point at q (rows: linear velocity [m/s], angular velocity [rad/s],
  /// base frame; columns after `link` are zero), so a force F at the point maps to joint torques
  /// j.topRows<3>().transpose() * F. A kinematics pass: leaves the link frames at q.
  void jacobian(const JointVector& q, int link, const Eigen::Vector3d& point, Eigen::MatrixXd& j);

  /// World position [m] of `point` [m, frame of link `link`] at the last frames computed (q = 0
  /// before the first pose pass).
  [[nodiscard]] Eigen::Vector3d point_position(int link, const Eigen::Vector3d& point) const;
  /// Linear rows of that point's Jacobian at the last frames, 3 x dof [m/rad] (columns after
  /// `link` are zero): the point's velocity is j dq and a force F there maps to j^T F.
  void point_jacobian(int link, const Eigen::Vector3d& point,
                      Eigen::Matrix<double, 3, Eigen::Dynamic>& j) const;

 private:
  /// Constant data of moving link i, in its own frame (= the URDF child link frame).
  struct Link {
    Eigen::Matrix3d r0;            ///< rotation parent frame <- this frame at q = 0
    Eigen::Vector3d p;             ///< this frame's origin in the parent frame [m]
    Eigen::Vector3d z;             ///< unit joint axis
    Eigen::Matrix3d zzt;           ///< z z^T, for Rodrigues' formula
    Eigen::Matrix3d zx;            ///< [z]x
    bool z_is_unit_z = false;      ///< z == (0, 0, 1) exactly: rotations() takes the short path
    double mass = 0.0;             ///< [kg]
    Eigen::Vector3d c;             ///< centre of mass [m]
    Eigen::Matrix3d inertia_com;   ///< about the centre of mass [kg m^2]
    Eigen::Matrix3d inertia_orig;  ///< about the frame origin [kg m^2]
  };
  /// Per-link values of one state.
  struct Frames {
    std::vector<Eigen::Matrix3d> r;  ///< rotation parent <- link at q
    std::vector<Eigen::Matrix3d> world_r;
    std::vector<Eigen::Vector3d> world_p;  ///< [m]
  };

  void check(const char* fn, const char* arg, Eigen::Index size) const;
  void check_link(const char* fn, int link) const;
  void rotations(const JointVector& q, std::vector<Eigen::Matrix3d>& r) const noexcept;
  void world_frames() noexcept;
  /// Newton-Euler with the rotations in `r`: tau = M ddq + C dq (+ g); dq / ddq may be null (0).
  void newton_euler(const std::vector<Eigen::Matrix3d>& r, const JointVector* dq,
                    const JointVector* ddq, bool with_gravity, JointVector& tau) noexcept;
  /// Newton-Euler at rest (dq = ddq = 0, gravity on): g(q).
  void gravity_only(const std::vector<Eigen::Matrix3d>& r, JointVector& g) noexcept;
  void composite_inertia(Eigen::MatrixXd& m) noexcept;

  std::vector<Link> links_;
  Eigen::Vector3d gravity_;  ///< [m/s^2], base frame
  Frames frames_;
  std::vector<Eigen::Matrix3d> gravity_r_;  // gravity()'s own rotations
  // Newton-Euler / composite-body scratch.
  std::vector<Eigen::Vector3d> w_, dw_, a_, f_, n_, ch_;
  std::vector<Eigen::Matrix3d> ci_;
  std::vector<double> cm_;
};

}  // namespace dteach::model
