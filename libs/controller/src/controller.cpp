// The cascade variable-stiffness controller (docs/controller.md has the laws and the choices).
#include "dteach/controller/controller.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <utility>

#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::controller {

namespace {

std::span<const double> entries(const JointVector& v) {
  return {v.data(), static_cast<std::size_t>(v.size())};
}

// Written out rather than std::clamp so a NaN limit cannot reach here (validate() refuses it).
double saturate(double v, double limit) noexcept { return std::min(std::max(v, -limit), limit); }

}  // namespace

std::string_view to_string(Mode m) noexcept {
  switch (m) {
    case Mode::position:
      return "position";
    case Mode::compliant:
      return "compliant";
    case Mode::force_free:
      return "force_free";
    case Mode::emergency_stop:
      return "emergency_stop";
  }
  return "unknown";
}

void Params::validate(int dof) const {
  Validator("controller").in_range("dof", dof, at_least(1.0), at_most(kMaxJoints));
  const Validator v("controller parameter");
  v.size("kp_position", entries(kp_position).size(), dof);
  v.size("kp_compliant", entries(kp_compliant).size(), dof);
  v.size("kd", entries(kd).size(), dof);
  v.size("k_torque", entries(k_torque).size(), dof);
  v.size("k_velocity", entries(k_velocity).size(), dof);
  v.size("tau_max", entries(tau_max).size(), dof);
  v.positive_each("kp_position", entries(kp_position));
  v.positive_each("kp_compliant", entries(kp_compliant));
  // The paper's modes go from large to small to zero stiffness; a compliant mode stiffer than
  // position mode is a swapped pair of lists, not a design.
  for (Eigen::Index i = 0; i < dof; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (kp_compliant[i] > kp_position[i]) {
      v.fail(Validator::joint("kp_compliant", j), kp_compliant[i],
             "must be <= " + Validator::joint("kp_position", j) + " = " +
                 format_shortest(kp_position[i]) + " (compliant is the softer mode)");
    }
  }
  v.non_negative_each("kd", entries(kd));
  v.non_negative_each("k_torque", entries(k_torque));
  v.non_negative_each("k_velocity", entries(k_velocity));
  v.positive_each("tau_max", entries(tau_max));
  v.positive("estop_speed", estop_speed);
  v.positive("estop_band", estop_band);
}

Controller::Controller(Params params, int dof) : params_(std::move(params)), dof_(dof) {
  params_.validate(dof);
  state_.q_eq = JointVector::Zero(dof);
}

void Controller::reset(const JointVector& q) noexcept {
  state_.mode = Mode::position;
  state_.commanded = Mode::position;
  state_.q_eq = q;  // same size as before: no allocation
  state_.estop_done = false;
}

void Controller::step(const Input& in, Output& out) noexcept {
  const Eigen::Index n = dof_;
  if (out.tau_m.size() != n) out.tau_m.resize(n);  // first call only
  if (out.tau_J_des.size() != n) out.tau_J_des.resize(n);

  // C1. Mode changes are edges of the command, so a command held for many periods is acted on once:
  // otherwise a held `compliant` would re-capture q_eq every period and never yield, and a held
  // `emergency_stop` would re-arm the e-stop after its hand-over.
  if (in.mode != state_.commanded) {
    state_.commanded = in.mode;
    state_.estop_done = false;
    // Commanding the mode already applied (the behaviour layer acknowledging the e-stop's
    // hand-over to compliant) keeps the equilibrium captured at the hand-over.
    if (in.mode != state_.mode) {
      state_.mode = in.mode;
      if (in.mode == Mode::compliant) state_.q_eq = in.q;
    }
  }
  // C7. Hand-over (Section IV.C): once the arm has (almost) stopped, the variable-stiffness
  // controller retakes it as a low-stiffness spring about where it stopped.
  if (state_.mode == Mode::emergency_stop && in.dq.norm() < params_.estop_speed) {
    state_.mode = Mode::compliant;
    state_.q_eq = in.q;
    state_.estop_done = true;
  }
  out.mode = state_.mode;

  const Params& p = params_;
  if (state_.mode == Mode::emergency_stop) {
    // C5, C6. Outside the stiffness controller: full torque against each joint's velocity. The
    // velocity is the motor's, collocated with the torque commanded: braking the motor on the sign
    // of the link velocity, across the elastic transmission, sustains a limit cycle of several
    // rad/s in a flexible-joint model (docs/controller.md). Inside the band |dtheta_i| < estop_band
    // the sign becomes s = dtheta_i / band and the gravity torque is blended in as (1 - |s|) g_i,
    // so a stopped joint holds itself instead of chattering at +-tau_max or sagging under gravity
    // (which would keep ||dq|| above estop_speed).
    for (Eigen::Index i = 0; i < n; ++i) {
      const double s = std::clamp(in.dtheta[i] / p.estop_band, -1.0, 1.0);
      const double tau = saturate((1.0 - std::abs(s)) * in.g[i] - p.tau_max[i] * s, p.tau_max[i]);
      out.tau_m[i] = tau;
      out.tau_J_des[i] = tau;
    }
    return;
  }

  const bool friction = in.tau_f.size() == n;
  for (Eigen::Index i = 0; i < n; ++i) {
    // Outer loop: PD with gravity compensation; the mode sets the stiffness (Fig. 3).
    double tau_d = in.g[i];
    switch (state_.mode) {
      case Mode::position:
        tau_d += p.kp_position[i] * (in.q_set[i] - in.q[i]) + p.kd[i] * (in.dq_set[i] - in.dq[i]);
        break;
      case Mode::compliant:
        // C2. A spring-damper about a fixed equilibrium: the set point plays no part.
        tau_d += p.kp_compliant[i] * (state_.q_eq[i] - in.q[i]) - p.kd[i] * in.dq[i];
        break;
      case Mode::force_free:  // C4: no stiffness, no outer damping
      case Mode::emergency_stop:
        break;
    }
    // Inner loop: joint-torque control with negative motor-velocity feedback for damping.
    double tau = tau_d + p.k_torque[i] * (tau_d - in.tau_J[i]) - p.k_velocity[i] * in.dtheta[i];
    if (friction) tau += in.tau_f[i];
    out.tau_J_des[i] = tau_d;
    out.tau_m[i] = saturate(tau, p.tau_max[i]);  // C8
  }
}

}  // namespace dteach::controller
