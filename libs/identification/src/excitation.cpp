// Excitation design (Fourier series, low condition number) and its simulated log.
#include "dteach/identification/excitation.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/sim/closed_loop.hpp"
#include "dteach/core/random.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/regressor.hpp"
#include "validate_unit.hpp"

namespace dteach::identification {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Quintic smoothstep envelope and its derivatives (0 -> 1 over [0, r], 1 -> 0 over [T - r, T]).
void envelope(double t, double T, double r, double& w, double& dw, double& ddw) {
  w = 1.0;
  dw = ddw = 0.0;
  if (r <= 0.0) return;
  double s = 0.0, sign = 1.0;
  if (t < r) {
    s = t / r;
  } else if (t > T - r) {
    s = (T - t) / r;
    sign = -1.0;
  } else {
    return;
  }
  s = std::clamp(s, 0.0, 1.0);
  w = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
  dw = sign * 30.0 * s * s * (1.0 - s) * (1.0 - s) / r;
  ddw = 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (r * r);
}

struct Design {
  const model::RobotModel* m;
  const ExcitationOptions* o;
  Regressor reg;
  model::RecursiveDynamics ws;
  int n, r_struct;
  JointVector lo, hi, center, half, dqmax, taumax;
  Design(const model::RobotModel& model, const ExcitationOptions& opt)
      : m(&model), o(&opt), reg(model), ws(model), n(model.dof()), r_struct(0) {}
};

// Largest fraction of each joint's position and velocity limit and of the torque limits used
// (checked at 20 Hz; the harmonics are below 2.5 Hz for the defaults).
void usage(Design& d, const FourierTrajectory& tr, JointVector& pj, JointVector& vj, double& tau) {
  pj = JointVector::Zero(d.n);
  vj = JointVector::Zero(d.n);
  tau = 0.0;
  JointVector q, dq, ddq, t(d.n);
  const auto& cal = d.m->calibration();
  for (double s = 0.0; s <= tr.duration_s + 1e-9; s += 0.05) {
    tr.evaluate(s, q, dq, ddq);
    d.ws.inverse_dynamics(q, dq, ddq, t);
    for (int j = 0; j < d.n; ++j) {
      const auto& jc = cal.joints[static_cast<std::size_t>(j)];
      pj(j) = std::max(pj(j), std::abs(q(j) - d.center(j)) / d.half(j));
      vj(j) = std::max(vj(j), std::abs(dq(j)) / jc.dq_max);
      // Motor torque ~ link torque + B ddq + friction (the deflection's own dynamics are small).
      const double tm = t(j) + jc.motor_inertia * ddq(j) + model::friction(jc, dq(j));
      tau = std::max(tau, std::abs(tm) / jc.tau_max);
    }
  }
}

void usage(Design& d, const FourierTrajectory& tr, double& pos, double& vel, double& tau) {
  JointVector pj, vj;
  usage(d, tr, pj, vj, tau);
  pos = pj.maxCoeff();
  vel = vj.maxCoeff();
}

// Scales each joint's coefficients into the position and velocity limits, then all of them
// together into the torque limits.
void fit_limits(Design& d, FourierTrajectory& tr) {
  const double mg = d.o->margin;
  for (int it = 0; it < 40; ++it) {
    JointVector pj, vj;
    double tau;
    usage(d, tr, pj, vj, tau);
    bool changed = false;
    for (int j = 0; j < d.n; ++j) {
      const double u = std::max(pj(j), vj(j));
      if (u > mg) {
        const double k = 0.98 * mg / u;
        tr.a.row(j) *= k;
        tr.b.row(j) *= k;
        changed = true;
      }
    }
    if (tau > mg) {
      tr.a *= 0.9;
      tr.b *= 0.9;
      changed = true;
    }
    if (!changed) return;
  }
}

/// Eigenvalues (ascending) of A^T A scaled to unit diagonal, so that parameters of very different
/// magnitudes (masses, inertias, friction) weigh alike; columns that are zero stay zero.
Eigen::VectorXd equilibrated_eigenvalues(const Eigen::MatrixXd& ata) {
  Eigen::VectorXd dg = ata.diagonal().cwiseMax(0.0).cwiseSqrt();
  const double dmax = dg.maxCoeff();
  for (Eigen::Index c = 0; c < dg.size(); ++c) dg(c) = dg(c) > 1e-12 * dmax ? 1.0 / dg(c) : 0.0;
  const Eigen::MatrixXd s = dg.asDiagonal() * ata * dg.asDiagonal();
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s, Eigen::EigenvaluesOnly).eigenvalues();
}

double condition(Design& d, const FourierTrajectory& tr) {
  const int p = 10 * d.n;
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(p, p);
  RowMatrix y(d.n, p);
  JointVector q, dq, ddq;
  const int ns = d.o->design_samples;
  for (int k = 0; k < ns; ++k) {
    const double t = tr.ramp_s + (tr.duration_s - 2.0 * tr.ramp_s) * (k + 0.5) / ns;
    tr.evaluate(t, q, dq, ddq);
    d.reg.compute(q.data(), dq.data(), ddq.data(), y);
    ata.noalias() += y.transpose() * y;
  }
  const Eigen::VectorXd ev = equilibrated_eigenvalues(ata);
  // Eigenvalues ascending: the r_struct largest are the identifiable directions.
  const double lmin = ev(p - d.r_struct);
  if (!(lmin > 0.0)) return 1e30;
  return std::sqrt(ev(p - 1) / lmin);
}

int structural_rank(Design& d) {
  // Random states inside the limits: the rank of the stacked regressor is the number of base
  // parameters (the model's own identifiable combinations).
  Rng rng = Rng::stream(12345, 7, 7);
  const int p = 10 * d.n;
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(p, p);
  RowMatrix y(d.n, p);
  JointVector q(d.n), dq(d.n), ddq(d.n);
  for (int k = 0; k < 400; ++k) {
    for (int j = 0; j < d.n; ++j) {
      q(j) = rng.uniform(d.lo(j), d.hi(j));
      dq(j) = rng.uniform(-1.0, 1.0);
      ddq(j) = rng.uniform(-3.0, 3.0);
    }
    d.reg.compute(q.data(), dq.data(), ddq.data(), y);
    ata.noalias() += y.transpose() * y;
  }
  const Eigen::VectorXd ev = equilibrated_eigenvalues(ata);
  int r = 0;
  for (Eigen::Index k = 0; k < ev.size(); ++k) r += ev(k) > 1e-14 * ev.maxCoeff() ? 1 : 0;
  return r;
}

void random_coefficients(Rng& rng, FourierTrajectory& tr, int n, int h,
                         const JointVector& half) {
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < h; ++k) {
      // Amplitudes fall with the harmonic so velocity and acceleration stay comparable.
      const double s = half(j) / (k + 1);
      tr.a(j, k) = s * rng.uniform(-1.0, 1.0);
      tr.b(j, k) = s * rng.uniform(-1.0, 1.0);
    }
  }
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(4);
  o << v;
  return o.str();
}

}  // namespace

void ExcitationOptions::validate() const {
  const Validator v("excitation option");
  using detail::check;
  check(v, "duration_s", duration_s, above(0.0), at_most(3600.0), "[s]");
  check(v, "base_frequency_hz", base_frequency_hz, above(0.0), at_most(5.0), "[Hz]");
  v.in_range("harmonics", harmonics, at_least(1.0), at_most(20.0));
  check(v, "ramp_s", ramp_s, at_least(0.0), below(0.5 * duration_s),
        ramp_s >= 0.0
            ? "[s] (below duration_s / 2, as the motion ramps up and down: this ramp "
              "needs duration_s > " +
                  format_shortest(2.0 * ramp_s) + " s, it is " + format_shortest(duration_s) + " s)"
            : std::string("[s] (below duration_s / 2)"));
  v.in_range("margin", margin, above(0.0), at_most(1.0));
  v.in_range("candidates", candidates, at_least(1.0), unbounded());
  v.in_range("refinements", refinements, at_least(0.0), unbounded());
  v.in_range("design_samples", design_samples, at_least(20.0), unbounded());
  if (!std::isfinite(log_rate_hz) || !(log_rate_hz > 0.0) || std::fmod(1000.0, log_rate_hz) != 0.0)
    v.fail("log_rate_hz", log_rate_hz, "must divide the 1000 Hz control rate");
  v.in_range("taps", taps, at_least(0.0), at_most(50.0));
  check(v, "tap_peak_n", tap_peak_n, above(0.0), unbounded(), "[N]");
  check(v, "tap_duration_s", tap_duration_s, above(0.0), at_most(0.2), "[s]");
  check(v, "tap_spacing_s", tap_spacing_s, at_least(0.5), unbounded(), "[s]");
  v.non_negative("noise_scale", noise_scale);
  if (name.empty()) v.fail("name", "''", "must not be empty");
}

void FourierTrajectory::evaluate(double t, JointVector& q, JointVector& dq,
                                 JointVector& ddq) const {
  const auto n = q0.size();
  q.resize(n);
  dq.resize(n);
  ddq.resize(n);
  double w, dw, ddw;
  envelope(t, duration_s, ramp_s, w, dw, ddw);
  const double om = kTwoPi * f0;
  for (Eigen::Index j = 0; j < n; ++j) {
    double s = 0.0, ds = 0.0, dds = 0.0;
    for (Eigen::Index k = 0; k < a.cols(); ++k) {
      const double wk = om * static_cast<double>(k + 1);
      const double sn = std::sin(wk * t), cs = std::cos(wk * t);
      s += a(j, k) * sn + b(j, k) * (cs - 1.0);  // zero at t = 0
      ds += wk * (a(j, k) * cs - b(j, k) * sn);
      dds += -wk * wk * (a(j, k) * sn + b(j, k) * cs);
    }
    q(j) = q0(j) + w * s;
    dq(j) = dw * s + w * ds;
    ddq(j) = ddw * s + 2.0 * dw * ds + w * dds;
  }
}

ExcitationSummary DesignExcitation(const ExcitationOptions& o, const model::RobotModel& m) {
  o.validate();
  const int n = m.dof();
  Design d(m, o);
  const auto& cal = m.calibration();
  d.lo.resize(n);
  d.hi.resize(n);
  d.center.resize(n);
  d.half.resize(n);
  for (int j = 0; j < n; ++j) {
    const auto& jc = cal.joints[static_cast<std::size_t>(j)];
    d.lo(j) = jc.q_min;
    d.hi(j) = jc.q_max;
    d.center(j) = 0.5 * (jc.q_min + jc.q_max);
    d.half(j) = 0.5 * (jc.q_max - jc.q_min);
  }
  d.r_struct = structural_rank(d);

  FourierTrajectory best;
  best.f0 = o.base_frequency_hz;
  best.duration_s = o.duration_s;
  best.ramp_s = o.ramp_s;
  best.q0 = d.center;
  best.a = Eigen::MatrixXd::Zero(n, o.harmonics);
  best.b = Eigen::MatrixXd::Zero(n, o.harmonics);
  double best_cond = INFINITY;
  Rng rng = Rng::stream(o.seed, 1, 201);
  for (int c = 0; c < o.candidates; ++c) {
    FourierTrajectory tr = best;
    random_coefficients(rng, tr, n, o.harmonics, d.half);
    fit_limits(d, tr);
    const double k = condition(d, tr);
    if (k < best_cond) {
      best_cond = k;
      best = tr;
    }
  }
  for (int it = 0; it < o.refinements; ++it) {
    FourierTrajectory tr = best;
    const double step = 0.3 * (1.0 - static_cast<double>(it) / std::max(1, o.refinements)) + 0.05;
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < o.harmonics; ++k) {
        const double s = step * d.half(j) / (k + 1);
        tr.a(j, k) += s * rng.uniform(-1.0, 1.0);
        tr.b(j, k) += s * rng.uniform(-1.0, 1.0);
      }
    }
    fit_limits(d, tr);
    const double k = condition(d, tr);
    if (k < best_cond) {
      best_cond = k;
      best = tr;
    }
  }
  ExcitationSummary s;
  s.trajectory = best;
  s.condition_number = best_cond;
  s.base_rank = d.r_struct;
  usage(d, best, s.position_use, s.velocity_use, s.torque_use);

  // Simulation: position mode following the set point at 1 kHz, then the taps on the held arm.
  sim::ClosedLoopOptions co;
  co.arm.seed = o.seed;
  co.arm.noise_scale = o.noise_scale;
  co.log_rate_hz = o.log_rate_hz;
  sim::ClosedLoop loop(m, co);
  loop.reset(best.q0);
  const double h = co.control_period();
  const double tap_start = o.duration_s + 1.0;
  const double total = o.taps > 0 ? tap_start + o.taps * o.tap_spacing_s : o.duration_s + 0.5;
  loop.start_log(total);
  const long long dec = co.log_decimation();
  const auto periods = static_cast<long long>(std::llround(total / h));
  log::JointLog motor;
  motor.meta.name = log::motor_log_name(o.name);
  motor.layout.dof = n;
  motor.layout.set_channel(log::Channel::tau_J, true);
  const auto rows = static_cast<Eigen::Index>(periods / dec + 1);
  motor.samples.resize(motor.layout, rows);
  Eigen::Index row = 0;
  // Taps: a half-sine force at a point of a link, cycling through links and directions.
  struct Tap {
    int link;
    Eigen::Vector3d point, dir;
  };
  std::vector<Tap> tap_set;
  const int last = n - 1;
  const int mid = std::max(0, n - 3);
  const int low = std::max(0, n / 2 - 1);
  tap_set.push_back({last, {0.06, 0.0, 0.1}, {1, 0, 0}});
  tap_set.push_back({last, {0.06, 0.0, 0.1}, {0, 1, 0}});
  tap_set.push_back({last, {0.0, 0.06, 0.1}, {0, 0, 1}});
  tap_set.push_back({mid, {0.0, 0.05, 0.0}, {1, 0, 0}});
  tap_set.push_back({mid, {0.0, 0.05, 0.0}, {0, 1, 0}});
  tap_set.push_back({low, {0.0, 0.0, 0.0}, {0, 1, 0}});
  std::vector<log::Label> labels;
  JointVector q, dq, ddq, err_sum = JointVector::Zero(n);
  long long err_n = 0;
  for (long long k = 0; k <= periods; ++k) {
    const double t = static_cast<double>(k) * h;
    const double tm = std::min(t, o.duration_s);
    best.evaluate(tm, q, dq, ddq);
    loop.set_setpoint(q, t < o.duration_s ? dq : JointVector::Zero(n));
    if (t < o.duration_s) {
      err_sum += (q - loop.arm().q()).cwiseAbs2();
      ++err_n;
    }
    loop.clear_contacts();
    if (o.taps > 0 && t >= tap_start) {
      const int i = static_cast<int>(std::floor((t - tap_start) / o.tap_spacing_s));
      const double tt = t - tap_start - i * o.tap_spacing_s - 0.2;
      if (i < o.taps && tt >= 0.0 && tt < o.tap_duration_s) {
        const Tap& tp = tap_set[static_cast<std::size_t>(i) % tap_set.size()];
        sim::Contact c;
        c.link = tp.link;
        c.point = tp.point;
        c.force =
            o.tap_peak_n * std::sin(std::numbers::pi * tt / o.tap_duration_s) * tp.dir.normalized();
        loop.set_contacts(std::span<const sim::Contact>(&c, 1));
      }
    }
    const bool record = k % dec == 0 && row < rows;
    if (record) {
      motor.samples.t(row) = t;
      motor.samples[log::Channel::q].row(row) = loop.arm().theta().transpose();
      motor.samples[log::Channel::dq].row(row) = loop.arm().dtheta().transpose();
    }
    loop.step();
    if (record) {
      motor.samples[log::Channel::tau_J].row(row) = loop.command().tau_m.transpose();
      ++row;
    }
  }
  for (int i = 0; i < o.taps; ++i) {
    const double t0 = tap_start + i * o.tap_spacing_s + 0.2;
    labels.push_back({log::LabelKind::single_tap, t0, t0 + o.tap_duration_s + 0.3, 0});
  }
  log::Metadata meta;
  meta.name = o.name;
  meta.robot = cal.robot;
  meta.nominal_rate_hz = o.log_rate_hz;
  meta.source = "dteach synth excitation (seed " + std::to_string(o.seed) + ")";
  meta.extra["synth_generator"] = "dteach-excitation";
  meta.extra["synth_version"] = "1";
  meta.extra["synth_seed"] = std::to_string(o.seed);
  meta.extra["excitation_condition_number"] = format_shortest(best_cond);
  log::JointLog link = loop.finish_log(meta, labels);
  if (link.size() != row) {
    throw Error("synth excitation: the link log has " + std::to_string(link.size()) +
                " rows but the motor log " + std::to_string(row) + " (internal)");
  }
  motor.samples.resize(motor.layout, row);  // no-op when the sizes agree
  motor.samples.t = link.t();
  motor.meta = link.meta;  // with what finish_log added (dof, the model's provenance)
  motor.meta.name = log::motor_log_name(o.name);
  motor.meta.dof = n;
  motor.meta.extra[kLogKindKey] = kLogKindMotor;
  motor.meta.extra["motor_columns"] =
      "q = theta [rad], dq = dtheta [rad/s], tau_J = tau_m [Nm], held from its row";
  s.tracking_rms = err_n > 0 ? std::sqrt(err_sum.sum() / static_cast<double>(err_n * n)) : 0.0;
  s.logs.push_back(std::move(link));
  s.logs.push_back(std::move(motor));
  s.message = "designed and simulated";
  return s;
}

std::string ExcitationSummary::brief_report() const {
  return "excitation: cond " + fmt(condition_number) + " (base rank " + std::to_string(base_rank) +
         "), limits used: position " + fmt(position_use) + ", velocity " + fmt(velocity_use) +
         ", torque " + fmt(torque_use) + "; tracking RMS " + fmt(tracking_rms) + " rad; " +
         std::to_string(logs.empty() ? 0 : logs.front().size()) + " samples";
}

std::string ExcitationSummary::full_report() const {
  std::ostringstream o;
  o << brief_report() << "\nf0 = " << trajectory.f0 << " Hz, " << trajectory.a.cols()
    << " harmonics, duration " << trajectory.duration_s << " s, ramp " << trajectory.ramp_s
    << " s\n";
  o.precision(6);
  for (Eigen::Index j = 0; j < trajectory.a.rows(); ++j) {
    o << "joint " << j + 1 << ": q0 " << trajectory.q0(j) << "; a";
    for (Eigen::Index k = 0; k < trajectory.a.cols(); ++k) o << " " << trajectory.a(j, k);
    o << "; b";
    for (Eigen::Index k = 0; k < trajectory.b.cols(); ++k) o << " " << trajectory.b(j, k);
    o << "\n";
  }
  return o.str();
}

}  // namespace dteach::identification
