// Payload identification with the arm held (identify_payload.hpp, docs/identification.md
// "Payload identification"): a least-squares problem in the load's flange-frame parameters.
#include "dteach/identification/identify_payload.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/identification/identify.hpp"
#include "identify_data.hpp"
#include "identify_problem.hpp"
#include "validate_unit.hpp"

namespace dteach::identification {

namespace {

using detail::num;
using Mat10 = Eigen::Matrix<double, kLinkParams, kLinkParams>;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// S(a)^T S(b) = (a . b) 1 - b a^T, S(.) the cross-product matrix.
Eigen::Matrix3d cross_gram(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return a.dot(b) * Eigen::Matrix3d::Identity() - b * a.transpose();
}

Eigen::Matrix3d inertia_of(const LinkParams& p) {
  Eigen::Matrix3d i;
  i << p(4), p(5), p(6), p(5), p(7), p(8), p(6), p(8), p(9);
  return i;
}

void set_inertia(LinkParams& p, const Eigen::Matrix3d& i) {
  p(4) = i(0, 0);
  p(5) = i(0, 1);
  p(6) = i(0, 2);
  p(7) = i(1, 1);
  p(8) = i(1, 2);
  p(9) = i(2, 2);
}

// The body's parameters in the link frame: m' = m, h' = R h + m p and, with I about the origins,
// I' = R I R^T + S(R h)^T S(p) + S(p)^T S(R h) + m S(p)^T S(p) (parallel axes, expanded so that
// it stays linear in (m, h, I)).
LinkParams to_link(const LinkParams& f, const Eigen::Isometry3d& flange) {
  const Eigen::Matrix3d r = flange.linear();
  const Eigen::Vector3d p = flange.translation();
  const double m = f(0);
  const Eigen::Vector3d rh = r * f.segment<3>(1);
  LinkParams out;
  out(0) = m;
  out.segment<3>(1) = rh + m * p;
  set_inertia(out, r * inertia_of(f) * r.transpose() + cross_gram(rh, p) + cross_gram(p, rh) +
                       m * cross_gram(p, p));
  return out;
}

// theta (flange-frame parameters) of mass m, CoM c and inertia about the CoM ic.
LinkParams theta_of(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& ic) {
  LinkParams t;
  t(0) = m;
  t.segment<3>(1) = m * c;
  set_inertia(t, ic + m * cross_gram(c, c));
  return t;
}

// (m, c, ixx, ixy, ixz, iyy, iyz, izz about the CoM) of theta; m must be != 0.
LinkParams physical_of(const LinkParams& t) {
  const double m = t(0);
  const Eigen::Vector3d c = t.segment<3>(1) / m;
  LinkParams u;
  u(0) = m;
  u.segment<3>(1) = c;
  LinkParams ic;
  set_inertia(ic, inertia_of(t) - m * cross_gram(c, c));
  u.segment<6>(4) = ic.segment<6>(4);
  return u;
}

struct Fit {
  LinkParams theta;
  Eigen::MatrixXd cov_u;  // covariance of the fitted physical coordinates (4 or 10)
  double rss = 0.0;
};

double rss_of(const Mat10& g, const LinkParams& gv, double bb, const LinkParams& t) {
  return std::max(0.0, t.dot(g * t) - 2.0 * gv.dot(t) + bb);
}

// Mass and CoM with the inertia about the CoM held at ic: Gauss-Newton on the compressed
// quadratic |A theta(m, c) - b|^2 = theta^T G theta - 2 g^T theta + b^T b, from the linear fit
// of (m, h) with the inertia about the flange origin held at ic.
Fit fit_mass_com(const Mat10& g, const LinkParams& gv, double bb, const Eigen::Matrix3d& ic,
                 double var_scale) {
  LinkParams held = LinkParams::Zero();
  set_inertia(held, ic);
  const Eigen::Vector4d mh =
      g.topLeftCorner<4, 4>().ldlt().solve(gv.head<4>() - g.topRightCorner<4, 6>() * held.tail<6>());
  double m = mh(0);
  Eigen::Vector3d c = std::abs(m) > 0.0 ? Eigen::Vector3d(mh.tail<3>() / m) : Eigen::Vector3d::Zero();
  Eigen::Matrix<double, kLinkParams, 4> jac;
  for (int it = 0; it < 100; ++it) {
    const LinkParams t = theta_of(m, c, ic);
    jac.setZero();
    jac.col(0) = theta_of(1.0, c, Eigen::Matrix3d::Zero());
    for (int k = 0; k < 3; ++k) {
      LinkParams d = LinkParams::Zero();
      d(1 + k) = m;
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
      set_inertia(d, m * (cross_gram(e, c) + cross_gram(c, e)));
      jac.col(1 + k) = d;
    }
    const Eigen::Matrix4d h = jac.transpose() * g * jac;
    const Eigen::Vector4d step = h.ldlt().solve(jac.transpose() * (gv - g * t));
    m += step(0);
    c += step.tail<3>();
    if (step.cwiseAbs().maxCoeff() < 1e-13 * (1.0 + std::abs(m))) break;
  }
  Fit f;
  f.theta = theta_of(m, c, ic);
  f.rss = rss_of(g, gv, bb, f.theta);
  f.cov_u = var_scale * f.rss * (jac.transpose() * g * jac).inverse();
  return f;
}

// All ten, linear; the covariance of (m, c, I_c) by first-order propagation (central
// differences of physical_of).
Fit fit_all(const Mat10& g, const LinkParams& gv, double bb, double var_scale) {
  Fit f;
  const Eigen::Matrix<double, 10, 1> d = g.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
  const Mat10 gs = d.asDiagonal() * g * d.asDiagonal();
  const Mat10 gs_inv = gs.inverse();
  f.theta = d.asDiagonal() * (gs_inv * (d.asDiagonal() * gv));
  f.rss = rss_of(g, gv, bb, f.theta);
  const Mat10 cov_t = var_scale * f.rss * d.asDiagonal() * gs_inv * d.asDiagonal();
  Mat10 jac;
  for (int k = 0; k < kLinkParams; ++k) {
    const double step = 1e-6 * std::max(std::abs(f.theta(k)), 1e-6);
    LinkParams a = f.theta, b = f.theta;
    a(k) += step;
    b(k) -= step;
    jac.col(k) = (physical_of(a) - physical_of(b)) / (2.0 * step);
  }
  f.cov_u = jac * cov_t * jac.transpose();
  return f;
}

std::string mm(double v) { return format_fixed(1e3 * v, 1); }

// A standard error: two significant digits.
std::string sd2(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2g", v);
  return buf;
}

}  // namespace

void PayloadIdentifyOptions::validate() const {
  const Validator v("identify payload option");
  filter.validate();
  detail::check(v, "label_margin_s", label_margin_s, at_least(0.0), unbounded(), "[s]");
  detail::check(v, "inertia_max_rel_sd", inertia_max_rel_sd, above(0.0), unbounded(), "[-]");
}

Eigen::Matrix<double, kLinkParams, kLinkParams> flange_to_link_map(const Eigen::Isometry3d& flange) {
  Mat10 l;
  for (int k = 0; k < kLinkParams; ++k) l.col(k) = to_link(LinkParams::Unit(k), flange);
  return l;
}

PayloadIdentifySummary IdentifyPayload(const PayloadIdentifyOptions& o,
                                       const model::RobotModel& arm,
                                       std::span<const log::JointLog> logs) {
  o.validate();
  const int n = arm.dof();
  IdentifyOptions io;
  io.filter = o.filter;
  io.label_margin_s = o.label_margin_s;
  const detail::Prepared p = detail::prepare(io, n, detail::noise_of(arm), logs, false, false);
  PayloadIdentifySummary s;
  s.warnings = p.warnings;
  s.samples = p.q.rows();
  s.rate_hz = 1.0 / p.h;
  s.inertia_requested = o.inertia;
  s.inertia_sd.setConstant(kNaN);
  if (s.samples < 100) {
    throw InputError("identify payload: only " + std::to_string(s.samples) +
                     " contact-free samples after filtering (need >= 100)");
  }
  if (!(p.range.maxCoeff() >= io.min_range_rad)) {
    throw InputError("identify payload: no joint moves in the logs (every range < " +
                     num(io.min_range_rad) +
                     " rad): record a short excitation (dteach synth excitation --duration 10)");
  }

  // b = tau_J - (arm model torque + link friction), A = Y_last L, one row per sample and joint.
  Regressor reg(arm);
  const Eigen::VectorXd pi_arm = model_params(arm);
  const Mat10 l = flange_to_link_map(arm.flange());
  const Eigen::Index rows = s.samples * n;
  Eigen::Matrix<double, Eigen::Dynamic, kLinkParams> a(rows, kLinkParams);
  Eigen::VectorXd b(rows);
  detail::RowMatrix y(n, reg.params());
  const model::Calibration& cal = arm.calibration();
  for (Eigen::Index k = 0; k < s.samples; ++k) {
    const Eigen::VectorXd q = p.q.row(k).transpose(), dq = p.dq.row(k).transpose(),
                          ddq = p.ddq.row(k).transpose();
    reg.compute(q.data(), dq.data(), ddq.data(), y);
    const Eigen::VectorXd arm_tau = y * pi_arm;
    a.middleRows(k * n, n) = y.rightCols(kLinkParams) * l;
    for (int j = 0; j < n; ++j) {
      b(k * n + j) = p.tau(k, j) - arm_tau(j) -
                     model::link_friction(cal.joints[static_cast<std::size_t>(j)], p.dq(k, j));
    }
  }
  const Mat10 g = a.transpose() * a;
  const LinkParams gv = a.transpose() * b;
  const double bb = b.squaredNorm();
  {
    const Eigen::Matrix<double, 10, 1> d = g.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::SelfAdjointEigenSolver<Mat10> es(d.asDiagonal() * g * d.asDiagonal());
    const double lo = es.eigenvalues().minCoeff(), hi = es.eigenvalues().maxCoeff();
    s.condition_number = lo > 0.0 ? std::sqrt(hi / lo) : std::numeric_limits<double>::infinity();
  }
  // The low-pass makes neighbouring residuals correlated: ~2 fc h of the samples are independent,
  // so the variance of a fitted parameter is the naive one over that fraction.
  const double independent = std::min(1.0, 2.0 * o.filter.cutoff_hz * p.h);
  const double var_scale = 1.0 / (independent * std::max(1.0, static_cast<double>(rows) - 10.0));

  const Eigen::Matrix3d held =
      cal.payload ? cal.payload->inertia : Eigen::Matrix3d::Zero();
  Fit fit = fit_mass_com(g, gv, bb, held, var_scale);
  const double m_sd0 = std::sqrt(std::max(0.0, fit.cov_u(0, 0)));
  if (!(fit.theta(0) > 3.0 * m_sd0) || !std::isfinite(fit.theta(0))) {
    throw InputError("identify payload: the logs show no load on the flange (mass " +
                     num(fit.theta(0)) + " +- " + num(m_sd0) +
                     " kg); check the arm model (--init) or record a longer excitation");
  }
  if (o.inertia) {
    // Taken only when the excitation determines every entry (relative to the principal moments'
    // mean) and the result is a physical body; otherwise the mass/CoM fit stands.
    const Fit full = fit_all(g, gv, bb, var_scale);
    const LinkParams u = physical_of(full.theta);
    model::Payload trial;
    trial.mass = u(0);
    trial.com = u.segment<3>(1);
    LinkParams ip = LinkParams::Zero();
    ip.segment<6>(4) = u.segment<6>(4);
    trial.inertia = inertia_of(ip);
    Eigen::Matrix<double, 6, 1> sd;
    for (int k = 0; k < 6; ++k) sd(k) = std::sqrt(std::max(0.0, full.cov_u(4 + k, 4 + k)));
    const double scale = trial.inertia.trace() / 3.0;
    bool physical = true;
    try {
      trial.validate();
    } catch (const ConfigError&) {
      physical = false;
    }
    if (physical && scale > 0.0 && sd.maxCoeff() <= o.inertia_max_rel_sd * scale) {
      s.inertia_identified = true;
      fit = full;
      s.inertia_sd = sd;
    } else {
      s.warnings.push_back(
          "the payload inertia is not determined by these logs (largest standard error " +
          num(sd.maxCoeff()) + " kg m^2 against a mean principal moment of " + num(scale) +
          " kg m^2" + (physical ? "" : ", and the fit is not a physical body") +
          "): it is held at " + (cal.payload ? "the model's payload inertia" : "zero") +
          "; an excitation with fast wrist rotations (joints 5-7) shows it");
    }
  }
  const LinkParams u = physical_of(fit.theta);
  s.payload.name = "identified";
  s.payload.mass = u(0);
  s.payload.com = u.segment<3>(1);
  if (s.inertia_identified) {
    LinkParams ip = LinkParams::Zero();
    ip.segment<6>(4) = u.segment<6>(4);
    s.payload.inertia = inertia_of(ip);
  } else {
    s.payload.inertia = held;
  }
  s.mass_sd = std::sqrt(std::max(0.0, fit.cov_u(0, 0)));
  for (int k = 0; k < 3; ++k) s.com_sd(k) = std::sqrt(std::max(0.0, fit.cov_u(1 + k, 1 + k)));
  try {
    s.payload.validate();
  } catch (const ConfigError& e) {
    throw InputError(std::string("identify payload: the identified load is not valid: ") +
                     e.what());
  }
  // Residuals per joint, without and with the load.
  const Eigen::VectorXd r_with = b - a * fit.theta;
  s.tau_rms_without.resize(n);
  s.tau_rms_with.resize(n);
  for (int j = 0; j < n; ++j) {
    double s0 = 0.0, s1 = 0.0;
    for (Eigen::Index k = 0; k < s.samples; ++k) {
      s0 += b(k * n + j) * b(k * n + j);
      s1 += r_with(k * n + j) * r_with(k * n + j);
    }
    s.tau_rms_without(j) = std::sqrt(s0 / static_cast<double>(s.samples));
    s.tau_rms_with(j) = std::sqrt(s1 / static_cast<double>(s.samples));
  }
  return s;
}

std::string PayloadIdentifySummary::brief_report() const {
  const Eigen::Vector3d& c = payload.com;
  std::string r = "identify payload: " + format_fixed(payload.mass, 4) + " +- " + sd2(mass_sd) +
                  " kg, CoM (" + mm(c(0)) + ", " + mm(c(1)) + ", " + mm(c(2)) + ") +- (" +
                  sd2(1e3 * com_sd(0)) + ", " + sd2(1e3 * com_sd(1)) + ", " +
                  sd2(1e3 * com_sd(2)) + ") mm in the flange frame; inertia ";
  if (inertia_identified) {
    const Eigen::Vector3d d = payload.inertia.diagonal();
    r += "identified (ixx, iyy, izz) (" + num(d(0)) + ", " + num(d(1)) + ", " + num(d(2)) +
         ") kg m^2";
  } else {
    r += payload.inertia.isZero(0.0) ? "held at zero" : "held";
    if (inertia_requested) r += " (not determined by the logs)";
  }
  r += "; cond " + format_fixed(condition_number, 1) + ", " + std::to_string(samples) +
       " samples\n";
  return r;
}

std::string PayloadIdentifySummary::full_report() const {
  std::ostringstream o;
  o << brief_report();
  o << "tau_J residual RMS per joint without -> with the load [Nm]:\n";
  for (Eigen::Index j = 0; j < tau_rms_with.size(); ++j) {
    o << "  joint " << (j + 1) << "  " << format_fixed(tau_rms_without(j), 4) << " -> "
      << format_fixed(tau_rms_with(j), 4) << "\n";
  }
  if (inertia_identified) {
    static constexpr const char* kNames[] = {"ixx", "ixy", "ixz", "iyy", "iyz", "izz"};
    const int rr[] = {0, 0, 0, 1, 1, 2}, cc[] = {0, 1, 2, 1, 2, 2};
    for (int k = 0; k < 6; ++k) {
      o << "  inertia " << kNames[k] << " = " << num(payload.inertia(rr[k], cc[k])) << " +- "
        << num(inertia_sd(k)) << " kg m^2\n";
    }
  }
  for (const std::string& w : warnings) o << "warning: " << w << "\n";
  return o.str();
}

std::string payload_yaml(const PayloadIdentifySummary& s, const std::vector<std::string>& logs,
                         const std::string& arm_source) {
  std::ostringstream o;
  o << "# Payload identified by dteach identify --payload-only (docs/identification.md, "
       "\"Payload identification\"),\n# the arm held at: "
    << arm_source << "\n# logs:";
  for (const std::string& l : logs) o << " " << l;
  o << "\n# " << std::to_string(s.samples) << " contact-free samples; standard errors: mass "
    << sd2(s.mass_sd) << " kg, CoM (" << sd2(s.com_sd(0)) << ", " << sd2(s.com_sd(1)) << ", "
    << sd2(s.com_sd(2)) << ") m; inertia "
    << (s.inertia_identified ? "identified" : "held, not identified") << "\n"
    << "# Use: --payload THIS_FILE, or its payload map under a calibration's model.payload.\n";
  o << model::to_yaml(s.payload);
  return o.str();
}

}  // namespace dteach::identification
