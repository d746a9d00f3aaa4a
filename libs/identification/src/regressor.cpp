// Inertial-parameter regressor from the Newton-Euler recursion (docs/identification.md).
#include "dteach/identification/regressor.hpp"

#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/segment.hpp>

#include "dteach/core/error.hpp"

namespace dteach::identification {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

// I v = L(v) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]
Eigen::Matrix<double, 3, 6> lmat(const Eigen::Vector3d& v) {
  Eigen::Matrix<double, 3, 6> l;
  l << v.x(), v.y(), v.z(), 0.0, 0.0, 0.0,  //
      0.0, v.x(), 0.0, v.y(), v.z(), 0.0,   //
      0.0, 0.0, v.x(), 0.0, v.y(), v.z();
  return l;
}

}  // namespace

const std::array<const char*, kLinkParams>& link_param_names() noexcept {
  static const std::array<const char*, kLinkParams> names = {"m",   "mcx", "mcy", "mcz", "Ixx",
                                                             "Ixy", "Ixz", "Iyy", "Iyz", "Izz"};
  return names;
}

LinkParams to_params(const model::LinkInertial& l) noexcept {
  const Eigen::Vector3d& c = l.com;
  // Parallel axes: I_o = I_c + m (|c|^2 1 - c c^T).
  const Eigen::Matrix3d io =
      l.inertia + l.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  LinkParams p;
  p << l.mass, l.mass * c.x(), l.mass * c.y(), l.mass * c.z(), io(0, 0), io(0, 1), io(0, 2),
      io(1, 1), io(1, 2), io(2, 2);
  return p;
}

model::LinkInertial from_params(const LinkParams& p, const std::string& name) {
  if (!(p(0) > 0.0)) {
    throw InputError("link '" + name + "': mass " + std::to_string(p(0)) + " must be > 0 [kg]");
  }
  model::LinkInertial l;
  l.name = name;
  l.mass = p(0);
  l.com = p.segment<3>(1) / p(0);
  Eigen::Matrix3d io;
  io << p(4), p(5), p(6), p(5), p(7), p(8), p(6), p(8), p(9);
  const Eigen::Vector3d& c = l.com;
  l.inertia = io - l.mass * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  l.inertia = (0.5 * (l.inertia + l.inertia.transpose())).eval();
  return l;
}

Eigen::VectorXd model_params(const model::RobotModel& m) {
  Eigen::VectorXd p(kLinkParams * m.dof());
  for (int i = 0; i < m.dof(); ++i)
    p.segment<kLinkParams>(kLinkParams * i) = to_params(m.link_inertial(i));
  return p;
}

Regressor::Regressor(const model::RobotModel& m) : n_(m.dof()), a0_(-m.gravity()) {
  const KDL::Chain& chain = m.chain();
  for (int i = 0; i < n_; ++i) {
    const KDL::Segment& s = chain.getSegment(static_cast<unsigned int>(i));
    // RobotModel builds every segment as a RotAxis joint through the tip frame's origin (the URDF
    // child link frame), so pose(q) = [Rot(axis, q) R0, p0]: the origin does not move.
    const KDL::Frame f = s.pose(0.0);
    const KDL::Vector a = s.getJoint().JointAxis();
    Eigen::Matrix3d r0;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) r0(r, c) = f.M(r, c);
    }
    const Eigen::Vector3d ap = Eigen::Vector3d(a.x(), a.y(), a.z()).normalized();
    axis_parent_.push_back(ap);
    axis_child_.push_back(r0.transpose() * ap);
    origin_.emplace_back(f.p.x(), f.p.y(), f.p.z());
    r0_.push_back(r0);
  }
  r_.resize(static_cast<std::size_t>(n_));
  w_.resize(static_cast<std::size_t>(n_));
  dw_.resize(static_cast<std::size_t>(n_));
  a_.resize(static_cast<std::size_t>(n_));
}

void Regressor::compute(
    const double* q, const double* dq, const double* ddq,
    Eigen::Ref<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> y) noexcept {
  // Forward: velocities and accelerations of every link frame, in that frame.
  Eigen::Vector3d w = Eigen::Vector3d::Zero(), dw = Eigen::Vector3d::Zero(), a = a0_;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    r_[k] = Eigen::AngleAxisd(q[i], axis_parent_[k]).toRotationMatrix() * r0_[k];
    const Eigen::Matrix3d rt = r_[k].transpose();
    const Eigen::Vector3d& p = origin_[k];
    const Eigen::Vector3d& z = axis_child_[k];
    const Eigen::Vector3d a_new = rt * (a + dw.cross(p) + w.cross(w.cross(p)));
    const Eigen::Vector3d w_in = rt * w;
    w_[k] = w_in + z * dq[i];
    dw_[k] = rt * dw + z * ddq[i] + w_in.cross(z * dq[i]);
    a_[k] = a_new;
    w = w_[k];
    dw = dw_[k];
    a = a_new;
  }
  y.setZero();
  // Backward: each link's wrench about its origin (linear in its parameters) carried down.
  Eigen::Matrix<double, 6, kLinkParams> blk;
  for (int i = 0; i < n_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector3d& wi = w_[k];
    const Eigen::Vector3d& dwi = dw_[k];
    const Eigen::Vector3d& ai = a_[k];
    const Eigen::Matrix3d sw = skew(wi);
    blk.setZero();
    // f = m a + dw x h + w x (w x h)
    blk.block<3, 1>(0, 0) = ai;
    blk.block<3, 3>(0, 1) = skew(dwi) + sw * sw;
    // n = I dw + w x (I w) + h x a
    blk.block<3, 3>(3, 1) = -skew(ai);
    blk.block<3, 6>(3, 4) = lmat(dwi) + sw * lmat(wi);
    for (int j = i; j >= 0; --j) {
      const auto jk = static_cast<std::size_t>(j);
      y.block<1, kLinkParams>(j, kLinkParams * i) =
          axis_child_[jk].transpose() * blk.bottomRows<3>();
      if (j == 0) break;
      // Into the parent's frame: f' = R f, n' = R n + p x (R f).
      const Eigen::Matrix<double, 3, kLinkParams> f = r_[jk] * blk.topRows<3>();
      const Eigen::Matrix<double, 3, kLinkParams> nn =
          r_[jk] * blk.bottomRows<3>() + skew(origin_[jk]) * f;
      blk.topRows<3>() = f;
      blk.bottomRows<3>() = nn;
    }
  }
}

}  // namespace dteach::identification
