// Flexible-joint arm: linearly implicit midpoint integrator (see arm.hpp, docs/simulator.md).
#include "dteach/core/number.hpp"
#include "dteach/sim/arm.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::sim {

namespace {

/// Stream purpose of the torque-sensor noise (Rng::stream(seed, 0, purpose)).
constexpr std::uint64_t kStreamTorqueSensor = 101;

std::string num(double v) {
  return format_shortest(v);
}

[[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& rule) {
  throw ConfigError("arm option " + field + " = " + value + ": " + rule);
}

}  // namespace

void ArmOptions::validate() const {
  if (!(std::isfinite(dt) && dt > 0.0 && dt <= 0.01)) fail("dt", num(dt), "must be in (0, 0.01] s");
  if (!(std::isfinite(damping_scale) && damping_scale >= 0.0))
    fail("damping_scale", num(damping_scale), "must be finite and >= 0");
  if (!(std::isfinite(noise_scale) && noise_scale >= 0.0))
    fail("noise_scale", num(noise_scale), "must be finite and >= 0");
  if (max_contacts < 1 || max_contacts > 1024)
    fail("max_contacts", std::to_string(max_contacts), "must be in 1..1024");
}

FlexibleJointArm::FlexibleJointArm(const model::RobotModel& model, ArmOptions options)
    : model_(&model),
      options_(options),
      ws_(model),
      n_(model.dof()),
      noise_(Rng::stream(options.seed, 0, kStreamTorqueSensor)),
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
  }
  joints_ = cal.joints;
  for (auto* v : {&x_.q, &x_.dq, &x_.theta, &x_.dtheta, &a_prev_, &b_prev_, &tau_m_, &tau_J_,
                  &tau_J_meas_, &tau_c_, &q_mid_, &v_mid_, &w_mid_, &bias_, &f_l_, &f_m_,
                  &tau_star_, &s_, &p_, &rhs_, &dv_, &dw_}) {
    v->setZero(n);
  }
  m_.setZero(n, n);
  a_.setZero(n, n);
  jac_.setZero(6, n);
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

void FlexibleJointArm::gravity(JointVector& g) noexcept {
  if (options_.gravity) {
    ws_.gravity(x_.q, g);
  } else {
    g.setZero(n_);
  }
}

void FlexibleJointArm::accumulate_contacts(double t, const JointVector& q, const JointVector& dq,
                                           JointVector& tau) noexcept {
  tau.setZero();
  for (int c = 0; c < n_contacts_; ++c) {
    const Contact& ct = contacts_[static_cast<std::size_t>(c)];
    if (ct.link < 0 || ct.link >= n_) continue;
    ws_.jacobian(q, ct.link, ct.point, jac_);
    Eigen::Vector3d f = ct.force;
    if (ct.law != nullptr) {
      const Eigen::Vector3d x = ws_.position(q, ct.link, ct.point);
      const Eigen::Vector3d v = jac_.topRows<3>() * dq;
      f = ct.law->force(t, x, v);
    }
    tau.noalias() += jac_.topRows<3>().transpose() * f;
  }
}

void FlexibleJointArm::contact_torque(double t, JointVector& tau) noexcept {
  if (tau.size() != tau_c_.size()) return;
  accumulate_contacts(t, x_.q, x_.dq, tau);
}

Eigen::Vector3d FlexibleJointArm::point_position(int link, const Eigen::Vector3d& point) noexcept {
  if (link < 0 || link >= n_) return Eigen::Vector3d::Constant(std::nan(""));
  return ws_.position(x_.q, link, point);
}

Eigen::Vector3d FlexibleJointArm::point_velocity(int link, const Eigen::Vector3d& point) noexcept {
  if (link < 0 || link >= n_) return Eigen::Vector3d::Constant(std::nan(""));
  ws_.jacobian(x_.q, link, point, jac_);
  return jac_.topRows<3>() * x_.dq;
}

void FlexibleJointArm::update_sensor() noexcept {
  tau_J_ = k_.cwiseProduct(x_.theta - x_.q) + d_.cwiseProduct(x_.dtheta - x_.dq);
  for (Eigen::Index i = 0; i < tau_J_.size(); ++i) {
    const double sd = noise_sd_[i];
    tau_J_meas_[i] = tau_J_[i] + (sd > 0.0 ? sd * noise_.normal() : 0.0);
  }
}

void FlexibleJointArm::step() noexcept {
  const double h = options_.dt;
  // 1. Predicted midpoint of the slow terms (second order: the velocity uses the previous
  //    step's acceleration).
  q_mid_ = x_.q + (0.5 * h) * x_.dq;
  v_mid_ = x_.dq + (0.5 * h) * a_prev_;
  w_mid_ = x_.dtheta + (0.5 * h) * b_prev_;
  ws_.mass_matrix(q_mid_, m_);
  if (options_.gravity) {
    ws_.bias(q_mid_, v_mid_, bias_);
  } else {
    ws_.coriolis(q_mid_, v_mid_, bias_);
  }
  accumulate_contacts(t_ + 0.5 * h, q_mid_, v_mid_, tau_c_);
  f_l_ = tau_c_ - bias_;  // explicit link-side torque
  for (Eigen::Index i = 0; i < f_m_.size(); ++i) {
    const double tf =
        options_.friction ? model::friction(joints_[static_cast<std::size_t>(i)], w_mid_[i]) : 0.0;
    f_m_[i] = tau_m_[i] - tf;  // explicit motor-side torque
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
  ldlt_.compute(a_);
  dv_ = ldlt_.solve(rhs_);
  for (Eigen::Index i = 0; i < s_.size(); ++i) {
    dw_[i] = h * (f_m_[i] - tau_star_[i] + s_[i] * dv_[i]) / (b_[i] + h * s_[i]);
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
