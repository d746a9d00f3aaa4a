// Contact-torque estimation: static model inversion and the generalized-momentum observer
// (docs/controller.md, "Contact-torque estimation").
#include "dteach/estimator/estimator.hpp"

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::estimator {

namespace {

// Step of the central difference of M along dq, in rad of joint motion: near the optimum
// eps^(1/3) ~ 6e-6 for a second-order difference, so truncation (~h^2) and round-off
// (~1e-16 / h) errors are both ~1e-10 relative.
constexpr double kDiffStep = 1e-5;

/// Mdot(q, dq) dq by a central difference of M along dq (E5), preallocated: no allocation per
/// call.
struct MassDerivative {
  explicit MassDerivative(int dof)
      : m_plus(dof, dof), m_minus(dof, dof), q_shift(dof), tmp(dof) {}

  // E5. Mdot = sum_k dM/dq_k dq_k is the derivative of M along the direction dq, so
  // Mdot dq ~ [M(q + e dq) - M(q - e dq)] dq / (2 e), with e chosen so the largest joint moves
  // kDiffStep. With Mdot = C + C^T (skew-symmetry of Mdot - 2C for Christoffel-symbol C) this
  // gives C^T dq = Mdot dq - C dq without forming C.
  void times_dq(model::RecursiveDynamics& rd, const JointVector& q, const JointVector& dq,
                JointVector& out) noexcept {
    const double vmax = dq.cwiseAbs().maxCoeff();
    if (!(vmax > 0.0)) {  // at rest (or NaN input): no velocity, Mdot dq = 0
      out.setZero();
      return;
    }
    const double e = kDiffStep / vmax;
    q_shift = q + e * dq;
    rd.mass_matrix(q_shift, m_plus);
    q_shift = q - e * dq;
    rd.mass_matrix(q_shift, m_minus);
    tmp.noalias() = m_plus * dq;
    tmp.noalias() -= m_minus * dq;
    out = tmp / (2.0 * e);
  }

  Eigen::MatrixXd m_plus, m_minus;
  JointVector q_shift, tmp;
};

void add_friction(const model::RobotModel& m, const JointVector& dq, JointVector& tau) noexcept {
  const auto& joints = m.calibration().joints;
  for (Eigen::Index i = 0; i < tau.size(); ++i) {
    tau[i] += model::link_friction(joints[static_cast<size_t>(i)], dq[i]);
  }
}

}  // namespace

std::string to_string(Method m) {
  switch (m) {
    case Method::static_model:
      return "static";
    case Method::momentum:
      return "momentum";
  }
  return "unknown";
}

void Options::validate(int dof) const {
  Validator("estimator").in_range("dof", dof, at_least(1.0), at_most(kMaxJoints));
  const Validator v("estimator option");
  if (method != Method::static_model && method != Method::momentum) {
    v.fail("method", std::to_string(static_cast<int>(method)), "must be static or momentum");
  }
  if (gain.size() != 0 && gain.size() != dof) {
    v.fail("gain", "has " + std::to_string(gain.size()) + " entries but the robot has " +
                       std::to_string(dof) + " joints (give one per joint, or none for " +
                       format_shortest(kDefaultGain) + " 1/s)");
  }
  // The rules carry the unit, which Validator's own checks do not write.
  const Bound lo = above(0.0);
  const Bound hi = unbounded();
  if (!Validator::within(inertia_scale, lo, hi)) {
    v.fail("inertia_scale", inertia_scale, Validator::rule(lo, hi) + " [-]");
  }
  for (Eigen::Index i = 0; i < gain.size(); ++i) {
    if (!Validator::within(gain[i], lo, hi)) {
      v.fail(Validator::joint("gain", static_cast<std::size_t>(i)), gain[i],
             Validator::rule(lo, hi) + " [1/s]");
    }
  }
}

void ObserverOptions::validate(int dof) const {
  // One set of checks: an Options with these parameters and the default (valid) method.
  Options o;
  static_cast<ObserverOptions&>(o) = *this;
  o.validate(dof);
}

JointVector ObserverOptions::gains(int dof) const {
  return gain.size() == 0 ? JointVector::Constant(dof, kDefaultGain) : gain;
}

void static_estimate(model::RecursiveDynamics& rd, const model::RobotModel& m, const Input& in,
                     JointVector& tau_ext, bool friction) {
  // E3 (sign convention E1, friction E2).
  rd.gravity(in.q, tau_ext);
  if (friction) add_friction(m, in.dq, tau_ext);
  tau_ext -= in.tau_J;
}

void coriolis_transpose_times_dq(model::RecursiveDynamics& rd, const JointVector& q,
                                 const JointVector& dq, JointVector& out) {
  const int dof = rd.dof();
  Eigen::MatrixXd mass(dof, dof);
  JointVector c(dof);
  rd.mass_and_bias(q, dq, mass, c, /*with_gravity=*/false);  // checks the sizes (InputError)
  MassDerivative md(dof);
  out.resize(dof);
  md.times_dq(rd, q, dq, out);
  out -= c;
}

// ---------------------------------------------------------------- momentum observer

struct MomentumObserver::Impl {
  Impl(const model::RobotModel& model, const ObserverOptions& o)
      : m(model),
        rd(model),
        md(model.dof()),
        gain(o.gains(model.dof())),
        friction(o.friction),
        scale(o.inertia_scale),
        mass(model.dof(), model.dof()),
        p(model.dof()),
        p_prev(model.dof()),
        beta(model.dof()),
        beta_prev(model.dof()),
        h(model.dof()),
        g(model.dof()),
        mdot_dq(model.dof()),
        r(JointVector::Zero(model.dof())) {}

  // beta = tau_J + C^T dq - g - tau_f, so that dp/dt = beta + tau_ext. One pose pass gives M(q)
  // and h = C dq + g; with C^T dq = Mdot dq - C dq (E5), C^T dq - g = Mdot dq - h, so g alone is
  // needed only when the inertial terms are scaled and gravity is not.
  void momentum_and_beta(const JointVector& q, const JointVector& dq,
                         const JointVector& tau_J) noexcept {
    rd.mass_and_bias(q, dq, mass, h);
    p.noalias() = mass * dq;
    md.times_dq(rd, q, dq, mdot_dq);
    if (scale == 1.0) {
      beta = tau_J + mdot_dq - h;
    } else {  // deliberate model mismatch: M and C scaled, gravity exact
      rd.gravity(q, g);
      p *= scale;
      // s C^T dq - g = s (Mdot dq - (h - g)) - g
      beta = tau_J + scale * (mdot_dq - (h - g)) - g;
    }
    if (friction) {
      const auto& joints = m.calibration().joints;
      for (Eigen::Index i = 0; i < beta.size(); ++i) {
        beta[i] -= model::link_friction(joints[static_cast<size_t>(i)], dq[i]);
      }
    }
  }

  const model::RobotModel& m;
  model::RecursiveDynamics rd;
  MassDerivative md;
  JointVector gain;
  bool friction;
  double scale;
  Eigen::MatrixXd mass;
  JointVector p, p_prev, beta, beta_prev, h, g, mdot_dq, r;
  double t_prev = 0.0;
  bool started = false;
};

MomentumObserver::MomentumObserver(const model::RobotModel& m, const ObserverOptions& options) {
  options.validate(m.dof());
  impl_ = std::make_unique<Impl>(m, options);
}

MomentumObserver::MomentumObserver(MomentumObserver&&) noexcept = default;
MomentumObserver& MomentumObserver::operator=(MomentumObserver&&) noexcept = default;
MomentumObserver::~MomentumObserver() = default;

void MomentumObserver::reset() noexcept {
  impl_->started = false;
  impl_->r.setZero();
}

const JointVector& MomentumObserver::estimate() const noexcept { return impl_->r; }

const JointVector& MomentumObserver::step(const Input& in) noexcept {
  Impl& s = *impl_;
  s.momentum_and_beta(in.q, in.dq, in.tau_J);
  const double dt = in.t - s.t_prev;
  if (s.started && dt > 0.0) {
    // E6. Over one interval the observer is dr/dt = K (w - r), w = dp/dt - beta = tau_ext. Taking w
    // constant over the interval at its mean (p difference exactly, beta by the trapezoid rule)
    // and solving exactly, r <- a r + (1 - a) w with a = exp(-K dt): the same observer as the
    // integral form, without an ever-growing integral to lose precision in, and stable for any
    // dt (explicit Euler on r diverges once K dt > 2, e.g. across a gap in a log).
    for (Eigen::Index i = 0; i < s.r.size(); ++i) {
      const double w = (s.p[i] - s.p_prev[i]) / dt - 0.5 * (s.beta[i] + s.beta_prev[i]);
      const double a = std::exp(-s.gain[i] * dt);
      s.r[i] = a * s.r[i] + (1.0 - a) * w;
    }
  }
  // First sample, or time not advancing: (re)start the integration here, keeping r.
  s.started = true;
  s.t_prev = in.t;
  s.p_prev.swap(s.p);  // equal-size dynamic vectors swap their storage pointers: no allocation
  s.beta_prev.swap(s.beta);
  return s.r;
}

// ---------------------------------------------------------------- the method Options selects

struct Estimator::Impl {
  Impl(const model::RobotModel& model, const Options& o)
      : m(model), method(o.method), friction(o.friction), r(JointVector::Zero(model.dof())) {
    // Only the selected method's state: the observer carries its own dynamics.
    if (method == Method::momentum) {
      observer.emplace(model, o);
    } else {
      rd.emplace(model);
    }
  }
  const model::RobotModel& m;
  Method method;
  bool friction;
  std::optional<MomentumObserver> observer;    // momentum
  std::optional<model::RecursiveDynamics> rd;  // static
  JointVector r;                               // the static estimate
};

Estimator::Estimator(const model::RobotModel& m, const Options& options) {
  options.validate(m.dof());
  impl_ = std::make_unique<Impl>(m, options);
}

Estimator::Estimator(Estimator&&) noexcept = default;
Estimator& Estimator::operator=(Estimator&&) noexcept = default;
Estimator::~Estimator() = default;

Method Estimator::method() const noexcept { return impl_->method; }

void Estimator::reset() noexcept {
  if (impl_->observer) impl_->observer->reset();
}

const JointVector& Estimator::step(const Input& in) noexcept {
  Impl& s = *impl_;
  if (s.observer) return s.observer->step(in);
  static_estimate(*s.rd, s.m, in, s.r, s.friction);
  return s.r;
}

const JointVector& Estimator::estimate() const noexcept {
  return impl_->observer ? impl_->observer->estimate() : impl_->r;
}

// ---------------------------------------------------------------- midpoint form

MidpointMomentumObserver::MidpointMomentumObserver(const model::RobotModel& m,
                                                   const ObserverOptions& options)
    : m_(&m) {
  options.validate(m.dof());
  gain_ = options.gains(m.dof());
  friction_ = options.friction;
  scale_ = options.inertia_scale;
  for (auto* v : {&r_, &dq_prev_, &tau_prev_, &w_, &tmp_}) v->setZero(m.dof());
}

void MidpointMomentumObserver::reset() noexcept {
  started_ = false;
  r_.setZero();
}

const JointVector& MidpointMomentumObserver::step(double t, const JointVector& dq,
                                                  const JointVector& tau_J,
                                                  const Eigen::MatrixXd& m_mid,
                                                  const JointVector& b_mid,
                                                  const JointVector& g_mean) noexcept {
  const double dt = t - t_prev_;
  if (started_ && dt > 0.0) {
    // docs/simulator.md, "Shared dynamics": mean(M ddq) over the interval = M_mid Delta dq /
    // Delta (midpoint rule); the mean of C dq + g likewise; tau_J by the trapezoid rule. With
    // the scale s the model's M and C are s times the true ones and g is exact:
    // s (M ddq + C dq) + g = s (M ddq + b) + (1 - s) g.
    w_ = dq - dq_prev_;
    tmp_.noalias() = m_mid * w_;
    w_ = tmp_ / dt + b_mid;
    if (scale_ != 1.0) w_ = scale_ * w_ + (1.0 - scale_) * g_mean;
    w_ -= 0.5 * (tau_J + tau_prev_);
    if (friction_) {
      const auto& joints = m_->calibration().joints;
      for (Eigen::Index i = 0; i < w_.size(); ++i) {
        // tau_ext = M ddq + C dq + g + tau_f,link - tau_J (E1, E2): the friction adds. (The sign
        // was never exercised while the simulator kept friction behind the sensor.)
        w_[i] += model::link_friction(joints[static_cast<size_t>(i)], 0.5 * (dq[i] + dq_prev_[i]));
      }
    }
    for (Eigen::Index i = 0; i < r_.size(); ++i) {
      const double a = std::exp(-gain_[i] * dt);
      r_[i] = a * r_[i] + (1.0 - a) * w_[i];
    }
  }
  started_ = true;
  t_prev_ = t;
  dq_prev_ = dq;
  tau_prev_ = tau_J;
  return r_;
}

// ---------------------------------------------------------------- logs

void estimate_log(const model::RobotModel& m, const Options& options, log::JointLog& lg,
                  const std::string& file) {
  const Where where{.file = file, .log = lg.meta.name, .row = -1, .column = ""};
  if (!lg.layout.has_channel(log::Channel::tau_J)) {
    throw InputError(context_message(
        where, "has no tau_J channel; estimating tau_ext needs measured joint torques"));
  }
  if (lg.dof() != m.dof()) {
    throw InputError(context_message(where, "has " + std::to_string(lg.dof()) +
                                                " joints but the robot model has " +
                                                std::to_string(m.dof())));
  }
  const int dof = m.dof();
  const log::Index rows = lg.size();
  SampleMatrix tau_ext(rows, dof);
  Estimator estimator(m, options);
  Input in{.t = 0.0, .q = JointVector(dof), .dq = JointVector(dof), .tau_J = JointVector(dof)};
  const SampleMatrix& Q = lg.q();
  const SampleMatrix& DQ = lg.dq();
  const SampleMatrix& TJ = lg.tau_J();
  for (log::Index k = 0; k < rows; ++k) {
    in.t = lg.t()[k];
    in.q = Q.row(k).transpose();
    in.dq = DQ.row(k).transpose();
    in.tau_J = TJ.row(k).transpose();
    tau_ext.row(k) = estimator.step(in).transpose();
  }
  std::string how;
  if (options.method == Method::static_model) {
    how = "static";
  } else {
    const JointVector gains = options.gains(dof);
    how = "momentum K=[";
    for (Eigen::Index i = 0; i < gains.size(); ++i) {
      how += (i ? "," : "") + format_shortest(gains[i]);
    }
    how += "] 1/s";
  }
  if (options.method == Method::momentum && options.inertia_scale != 1.0)
    how += ", inertia x" + format_shortest(options.inertia_scale);
  how += options.friction ? ", friction" : ", no friction";
  if (!m.calibration().robot.empty()) how += ", model " + m.calibration().robot;
  lg.samples[log::Channel::tau_ext] = std::move(tau_ext);
  lg.layout.set_channel(log::Channel::tau_ext, true);
  lg.meta.extra["tau_ext_estimator"] = how;
}

std::string LogsSummary::brief_report() const {
  std::string s = std::to_string(estimated.size()) + " log(s), " + std::to_string(samples) +
                  " samples, tau_ext by " + estimator;
  if (!copied.empty()) {
    s += "; " + std::to_string(copied.size()) + " motor log(s) copied unchanged (";
    for (size_t i = 0; i < copied.size(); ++i) s += (i ? ", " : "") + copied[i];
    s += ")";
  }
  return s;
}

LogsSummary estimate_logs(const model::RobotModel& m, const Options& options,
                          std::vector<log::JointLog>& logs, std::span<const std::string> files) {
  if (!files.empty() && files.size() != logs.size()) {
    throw ConfigError("estimate_logs: " + std::to_string(files.size()) + " file names for " +
                      std::to_string(logs.size()) + " logs");
  }
  LogsSummary s;
  for (std::size_t k = 0; k < logs.size(); ++k) {
    log::JointLog& lg = logs[k];
    if (log::is_motor_log(lg.meta)) {
      s.copied.push_back(lg.meta.name);
      continue;
    }
    estimate_log(m, options, lg, files.empty() ? std::string() : files[k]);
    s.estimated.push_back(lg.meta.name);
    s.samples += lg.size();
    if (s.estimator.empty()) s.estimator = lg.meta.extra.at("tau_ext_estimator");
  }
  return s;
}

}  // namespace dteach::estimator
