// Flexible-joint arm: linearly implicit midpoint integrator (see arm.hpp, docs/simulator.md).
#include "dteach/sim/arm.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::sim {

namespace {

/// Stream purpose of the torque-sensor noise (Rng::stream(seed, 0, purpose)).
constexpr std::uint64_t kStreamTorqueSensor = 101;
/// Stream purpose of the link encoders' velocity noise.
constexpr std::uint64_t kStreamEncoder = 102;

}  // namespace

void ArmOptions::validate() const {
  const Validator v("arm option");
  if (!Validator::within(dt, above(0.0), at_most(0.01))) v.fail("dt", dt, "must be in (0, 0.01] s");
  v.non_negative("damping_scale", damping_scale);
  v.non_negative("noise_scale", noise_scale);
  if (max_contacts < 1 || max_contacts > 1024)
    v.fail("max_contacts", std::to_string(max_contacts), "must be in 1..1024");
  if (!Validator::within(encoder_resolution, at_least(0.0), at_most(0.01)))
    v.fail("encoder_resolution", encoder_resolution, "must be in [0, 0.01] rad");
  if (!Validator::within(velocity_noise, at_least(0.0), at_most(1.0)))
    v.fail("velocity_noise", velocity_noise, "must be in [0, 1] rad/s");
  if (!Validator::within(stop_stiffness, above(0.0), unbounded()))
    v.fail("stop_stiffness", stop_stiffness, "must be a finite number > 0 [Nm/rad]");
  v.non_negative("stop_damping_ratio", stop_damping_ratio);
}

FlexibleJointArm::FlexibleJointArm(const model::RobotModel& model, ArmOptions options)
    : model_(&model),
      options_(options),
      dyn_(model),
      n_(model.dof()),
      noise_(Rng::stream(options.seed, 0, kStreamTorqueSensor)),
      encoder_noise_(Rng::stream(options.seed, 0, kStreamEncoder)),
      ldlt_(model.dof()) {
  options_.validate();
  const auto& cal = model.calibration();
  if (static_cast<int>(cal.joints.size()) != n_) {
    throw ConfigError("arm: the model's calibration has " + std::to_string(cal.joints.size()) +
                      " joints but the chain has " + std::to_string(n_));
  }
  const auto n = static_cast<Eigen::Index>(n_);
  b_.resize(n);
  k_.resize(n);
  d_.resize(n);
  noise_sd_.resize(n);
  q_lo_.resize(n);
  q_hi_.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& j = cal.joints[static_cast<std::size_t>(i)];
    if (!(j.motor_inertia > 0.0) || !(j.stiffness > 0.0) || !(j.damping >= 0.0)) {
      throw ConfigError("arm: joint '" + j.name + "' needs motor_inertia > 0, stiffness > 0, " +
                        "damping >= 0 (calibration)");
    }
    b_[i] = j.motor_inertia;
    k_[i] = j.stiffness;
    d_[i] = j.damping * options_.damping_scale;
    noise_sd_[i] = j.torque_noise * options_.noise_scale;
    q_lo_[i] = j.q_min;
    q_hi_[i] = j.q_max;
  }
  joints_ = cal.joints;
  for (auto* v : {&x_.q, &x_.dq, &x_.theta, &x_.dtheta, &a_prev_, &b_prev_, &tau_m_, &tau_J_,
                  &tau_J_meas_, &tau_c_, &q_meas_, &dq_meas_, &tau_stop_, &stop_d_, &stop_c_, &q_mid_, &v_mid_, &w_mid_, &bias_, &f_l_, &f_m_,
                  &tau_star_, &s_, &p_, &rhs_, &dv_, &dw_}) {
    v->setZero(n);
  }
  m_.setZero(n, n);
  a_.setZero(n, n);
  jac_.setZero(3, n);
  contacts_.resize(static_cast<std::size_t>(options_.max_contacts));
  update_sensor();
}

FlexibleJointArm::FlexibleJointArm(FlexibleJointArm&&) noexcept = default;
FlexibleJointArm::~FlexibleJointArm() = default;

void FlexibleJointArm::reset(const JointVector& q, const JointVector& dq) {
  const auto n = static_cast<Eigen::Index>(n_);
  if (q.size() != n || (dq.size() != 0 && dq.size() != n)) {
    throw ConfigError("arm reset: q has " + std::to_string(q.size()) + " and dq " +
                      std::to_string(dq.size()) + " entries; expected dof = " +
                      std::to_string(n_));
  }
  x_.q = q;
  if (dq.size() == 0) {
    x_.dq.setZero();
  } else {
    x_.dq = dq;
  }
  gravity(bias_);
  x_.theta = x_.q + bias_.cwiseQuotient(k_);
  x_.dtheta = x_.dq;
  tau_m_ = bias_;
  t_ = 0.0;
  steps_ = 0;
  a_prev_.setZero();
  b_prev_.setZero();
  tau_c_.setZero();
  n_contacts_ = 0;
  update_sensor();
}

void FlexibleJointArm::reset(const ArmState& s) {
  const auto n = static_cast<Eigen::Index>(n_);
  if (s.q.size() != n || s.dq.size() != n || s.theta.size() != n || s.dtheta.size() != n) {
    throw ConfigError("arm reset: every state vector needs dof = " + std::to_string(n_) +
                      " entries");
  }
  x_ = s;
  tau_m_.setZero();
  t_ = 0.0;
  steps_ = 0;
  a_prev_.setZero();
  b_prev_.setZero();
  tau_c_.setZero();
  n_contacts_ = 0;
  update_sensor();
}

void FlexibleJointArm::set_motor_torque(const JointVector& tau_m) noexcept {
  if (tau_m.size() == tau_m_.size()) tau_m_ = tau_m;
}

bool FlexibleJointArm::set_contacts(std::span<const Contact> contacts) noexcept {
  const std::size_t keep = std::min(contacts.size(), contacts_.size());
  std::copy_n(contacts.begin(), keep, contacts_.begin());
  n_contacts_ = static_cast<int>(keep);
  return keep == contacts.size();
}

void FlexibleJointArm::gravity(JointVector& g) noexcept { gravity_at(x_.q, g); }

void FlexibleJointArm::gravity_at(const JointVector& q, JointVector& g) noexcept {
  if (g.size() != n_) g.resize(n_);
  if (options_.gravity && q.size() == n_) {
    dyn_.gravity(q, g);
  } else {
    g.setZero();
  }
}

// The frames of dyn_ must be those of q (mass_and_bias or kinematics at q just before).
void FlexibleJointArm::accumulate_contacts(double t, const JointVector& dq,
                                           JointVector& tau) noexcept {
  tau.setZero();
  for (int c = 0; c < n_contacts_; ++c) {
    const Contact& ct = contacts_[static_cast<std::size_t>(c)];
    if (ct.link < 0 || ct.link >= n_) continue;
    dyn_.point_jacobian(ct.link, ct.point, jac_);
    Eigen::Vector3d f = ct.force;
    if (ct.law != nullptr && ct.law->state_dependent()) {
      const Eigen::Vector3d x = dyn_.point_position(ct.link, ct.point);
      const Eigen::Vector3d v = jac_ * dq;
      f = ct.law->force(t, x, v);
    } else if (ct.law != nullptr) {
      f = ct.law->force(t, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    }
    tau.noalias() += jac_.transpose() * f;
  }
}

void FlexibleJointArm::contact_torque(double t, JointVector& tau) noexcept {
  if (tau.size() != tau_c_.size()) return;
  if (n_contacts_ == 0) {
    tau.setZero();
    return;
  }
  dyn_.kinematics(x_.q);
  accumulate_contacts(t, x_.dq, tau);
}

Eigen::Vector3d FlexibleJointArm::point_position(int link, const Eigen::Vector3d& point) noexcept {
  if (link < 0 || link >= n_) return Eigen::Vector3d::Constant(std::nan(""));
  dyn_.kinematics(x_.q);
  return dyn_.point_position(link, point);
}

Eigen::Vector3d FlexibleJointArm::point_velocity(int link, const Eigen::Vector3d& point) noexcept {
  if (link < 0 || link >= n_) return Eigen::Vector3d::Constant(std::nan(""));
  dyn_.kinematics(x_.q);
  dyn_.point_jacobian(link, point, jac_);
  return jac_ * x_.dq;
}

bool FlexibleJointArm::point_jacobian(int link, const Eigen::Vector3d& point, Eigen::Vector3d& x,
                                      Eigen::Matrix<double, 3, Eigen::Dynamic>& j) noexcept {
  if (link < 0 || link >= n_ || j.cols() != n_) return false;  // no resize: no allocation
  dyn_.kinematics(x_.q);
  x = dyn_.point_position(link, point);
  dyn_.point_jacobian(link, point, j);
  return true;
}

void FlexibleJointArm::update_sensor() noexcept {
  tau_J_ = k_.cwiseProduct(x_.theta - x_.q) + d_.cwiseProduct(x_.dtheta - x_.dq);
  for (Eigen::Index i = 0; i < tau_J_.size(); ++i) {
    const double sd = noise_sd_[i];
    tau_J_meas_[i] = tau_J_[i] + (sd > 0.0 ? sd * noise_.normal() : 0.0);
  }
  const double res = options_.encoder_resolution;
  const double vsd = options_.velocity_noise;
  if (res > 0.0) {
    for (Eigen::Index i = 0; i < q_meas_.size(); ++i) q_meas_[i] = res * std::round(x_.q[i] / res);
  } else {
    q_meas_ = x_.q;
  }
  dq_meas_ = x_.dq;
  if (vsd > 0.0) {
    for (Eigen::Index i = 0; i < dq_meas_.size(); ++i) dq_meas_[i] += vsd * encoder_noise_.normal();
  }
}

void FlexibleJointArm::step() noexcept {
  const double h = options_.dt;
  // 1. Predicted midpoint of the slow terms (second order: the velocity uses the previous
  //    step's acceleration).
  q_mid_ = x_.q + (0.5 * h) * x_.dq;
  v_mid_ = x_.dq + (0.5 * h) * a_prev_;
  w_mid_ = x_.dtheta + (0.5 * h) * b_prev_;
  // One pose pass for M, C dq + g and every contact's Jacobian (model::RecursiveDynamics).
  dyn_.mass_and_bias(q_mid_, v_mid_, m_, bias_, options_.gravity);
  accumulate_contacts(t_ + 0.5 * h, v_mid_, tau_c_);
  f_l_ = tau_c_ - bias_;  // explicit link-side torque
  for (Eigen::Index i = 0; i < f_m_.size(); ++i) {
    f_m_[i] = tau_m_[i];  // explicit motor-side torque
    if (!options_.friction) continue;
    // docs/model.md, "Friction": the link-side share acts between the sensor and the link (at
    // the link velocity, so tau_J carries it), the rest behind the sensor at the motor velocity.
    const model::JointCalibration& jc = joints_[static_cast<std::size_t>(i)];
    f_l_[i] -= model::link_friction(jc, v_mid_[i]);
    f_m_[i] -= model::motor_friction(jc, w_mid_[i]);
  }

  // 2. Implicit midpoint rule on the joint coupling with M frozen. With u = dtheta - dq and
  //    Delta the change over the step, the mean joint torque is
  //      tau_mid = K delta_n + S (u_n + u_n+1) = tau* + S (Delta w - Delta v),
  //    S = h K / 4 + D / 2, tau* = K delta_n + 2 S u_n. Eliminating the (diagonal) motor side:
  //      (M + diag(h S B / (B + h S))) Delta v = h [(1 - P) tau* + f_l + P f_m],
  //      Delta w = h (f_m - tau* + S Delta v) / (B + h S),  P = h S / (B + h S).
  s_ = (0.25 * h) * k_ + 0.5 * d_;
  tau_star_ = k_.cwiseProduct(x_.theta - x_.q) + 2.0 * s_.cwiseProduct(x_.dtheta - x_.dq);
  a_ = m_;
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    const double den = b_[i] + h * s_[i];
    p_[i] = h * s_[i] / den;
    a_(i, i) += h * s_[i] * b_[i] / den;
    rhs_[i] = h * ((1.0 - p_[i]) * tau_star_[i] + f_l_[i] + p_[i] * f_m_[i]);
  }
  // End stops: for a joint whose predicted midpoint is beyond a limit, the mean stop torque over
  // the step with trapezoidal positions, -k (q_n - lim + h/2 dq_n + h/4 Delta v) - d (dq_n +
  // Delta v / 2), goes into the implicit solve like the joint springs (stable for any k).
  tau_stop_.setZero();
  if (options_.joint_limits) {
    const double ks = options_.stop_stiffness;
    for (Eigen::Index i = 0; i < s_.size(); ++i) {
      double lim = 0.0;
      if (q_mid_[i] > q_hi_[i]) {
        lim = q_hi_[i];
      } else if (q_mid_[i] < q_lo_[i]) {
        lim = q_lo_[i];
      } else {
        stop_d_[i] = -1.0;  // inactive
        continue;
      }
      const double ds = 2.0 * options_.stop_damping_ratio * std::sqrt(ks * m_(i, i));
      stop_d_[i] = ds;
      stop_c_[i] = -ks * (x_.q[i] - lim + 0.5 * h * x_.dq[i]) - ds * x_.dq[i];
      a_(i, i) += h * (0.25 * h * ks + 0.5 * ds);
      rhs_[i] += h * stop_c_[i];
    }
  }
  ldlt_.compute(a_);
  dv_ = ldlt_.solve(rhs_);
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    dw_[i] = h * (f_m_[i] - tau_star_[i] + s_[i] * dv_[i]) / (b_[i] + h * s_[i]);
  }
  if (options_.joint_limits) {
    const double ks = options_.stop_stiffness;
    for (Eigen::Index i = 0; i < s_.size(); ++i) {
      if (stop_d_[i] >= 0.0) tau_stop_[i] = stop_c_[i] - (0.25 * h * ks + 0.5 * stop_d_[i]) * dv_[i];
    }
  }

  // 3. Trapezoidal positions, new velocities.
  x_.q += (0.5 * h) * (2.0 * x_.dq + dv_);
  x_.theta += (0.5 * h) * (2.0 * x_.dtheta + dw_);
  x_.dq += dv_;
  x_.dtheta += dw_;
  a_prev_ = dv_ / h;
  b_prev_ = dw_ / h;
  ++steps_;
  t_ = static_cast<double>(steps_) * h;
  update_sensor();
}

}  // namespace dteach::sim
