// Identification with Ceres: the inertial (log-Cholesky pseudo-inertia) + link friction, motor
// side (friction + motor inertia) and elasticity problems solved in turn, and the held-out
// evaluation (docs/identification.md).
#include "dteach/identification/identify.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/estimator/estimator.hpp"
#include "dteach/identification/regressor.hpp"
#include "identify_data.hpp"
#include "identify_problem.hpp"
#include "identify_stages.hpp"

namespace dteach::identification {

using namespace detail;

namespace {

// ---------------------------------------------------------------- motor side: B + friction
// The friction parameters that scale the torque (not phi2, phi3, stribeck_velocity).
bool amplitude(FrictionModel m, int k) { return m == FrictionModel::sigmoid ? k == 0 : k != 4; }

// With `fit_friction` false only B is fitted, the motor-side friction (the calibration's, after
// a link-side fit) held.
void solve_motor(Stages& st, bool fit_friction) {
  const IdentifyOptions& o = st.o;
  const model::RobotModel& initial = st.initial;
  const Prepared& p = st.p;
  const std::vector<bool>& moves = st.moves;
  const std::unique_ptr<ceres::LossFunction>& loss = st.loss;
  const int passes = st.passes;
  const int n = initial.dof();
  IdentifySummary& s = st.s;
  bool& all_converged = st.all_converged;
  s.friction_done = true;
  const model::RobotModel m0 = initial.with_calibration(initial.calibration());
  s.motor_rms_initial = rms_cols(motor_residuals(m0, p));
  const int nf = friction_size(o.friction_model);
  const std::vector<std::string> fnames = friction_names(o.friction_model);
  for (int j = 0; j < n; ++j) {
    auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
    if (!moves[static_cast<std::size_t>(j)]) continue;
    Eigen::VectorXd acc = p.ddtheta.col(j), vel = p.dtheta.col(j);
    Eigen::VectorXd rhs = p.tau_m.col(j) - p.tau.col(j);
    Eigen::VectorXd sw = Eigen::VectorXd::Ones(acc.size());
    double b = jc.motor_inertia;
    // The motor side carries (1 - link_share) of the curve (docs/model.md, "Friction"): the fit
    // is of that part, written back as the curve. With no motor share only B is identified.
    const double ms = 1.0 - jc.friction_link_share;
    const bool fit = fit_friction && ms > 0.0;
    std::vector<double> fv = friction_start(o.friction_model, jc);
    const std::vector<double> f_init = friction_values(o.friction_model, jc);
    for (int k = 0; k < nf; ++k) {
      if (amplitude(o.friction_model, k)) fv[static_cast<std::size_t>(k)] *= ms;
    }
    ceres::Solver::Summary cs;
    for (int pass = 0; pass < passes; ++pass) {
      ceres::Problem::Options po;
      ceres::Problem problem(po);
      problem.AddResidualBlock(new MotorCost(&acc, &vel, &rhs, &sw, o.friction_model), nullptr,
                               &b, fv.data());
      problem.SetParameterLowerBound(&b, 0, 1e-6);
      if (!fit) {
        problem.SetParameterBlockConstant(fv.data());
      } else if (o.friction_model == FrictionModel::sigmoid) {
        problem.SetParameterLowerBound(fv.data(), 0, 0.0);
        problem.SetParameterLowerBound(fv.data(), 1, 1e-3);
        problem.SetParameterUpperBound(fv.data(), 1, 1e3);
        problem.SetParameterLowerBound(fv.data(), 2, -1.0);
        problem.SetParameterUpperBound(fv.data(), 2, 1.0);
      } else {
        problem.SetParameterLowerBound(fv.data(), 0, 0.0);
        problem.SetParameterLowerBound(fv.data(), 1, 0.0);
        if (o.friction_model == FrictionModel::stribeck) {
          problem.SetParameterLowerBound(fv.data(), 3, 0.0);
          problem.SetParameterLowerBound(fv.data(), 4, 1e-3);
        }
      }
      ceres::Solve(solver_options(o), &problem, &cs);
      st.solved();
      if (pass + 1 < passes) {
        std::vector<double> r(static_cast<std::size_t>(acc.size()));
        Eigen::VectorXd one = Eigen::VectorXd::Ones(acc.size());
        MotorCost c(&acc, &vel, &rhs, &one, o.friction_model);
        const double* xs[2] = {&b, fv.data()};
        c.Evaluate(xs, r.data(), nullptr);
        for (Eigen::Index k = 0; k < acc.size(); ++k)
          sw(k) = std::sqrt(loss_weight(loss.get(), r[static_cast<std::size_t>(k)]));
        continue;
      }
      if (cs.termination_type != ceres::CONVERGENCE) all_converged = false;
      const double n_eff = std::max(
          1.0, static_cast<double>(acc.size()) * std::min(1.0, 2.0 * o.filter.cutoff_hz * p.h));
      const double sigma2 = 2.0 * cs.final_cost / std::max(1.0, n_eff - 1.0 - nf);
      const double scale = sigma2 * n_eff / static_cast<double>(acc.size());
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      co.null_space_rank = -1;
      co.num_threads = 1;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> pairs = {{&b, &b},
                                                                    {fv.data(), fv.data()}};
      const bool have = cov.Compute(pairs, &problem);
      double cbb = kNaN;
      std::vector<double> cff(static_cast<std::size_t>(nf * nf), kNaN);
      if (have) {
        cov.GetCovarianceBlock(&b, &b, &cbb);
        if (fit) cov.GetCovarianceBlock(fv.data(), fv.data(), cff.data());
      }
      s.parameters.push_back({jc.name + ".motor_inertia", jc.motor_inertia, b,
                              std::sqrt(std::max(0.0, scale * cbb))});
      if (!fit) continue;
      for (int k = 0; k < nf; ++k) {
        const double u = amplitude(o.friction_model, k) ? 1.0 / ms : 1.0;
        fv[static_cast<std::size_t>(k)] *= u;
        s.parameters.push_back(
            {jc.name + "." + fnames[static_cast<std::size_t>(k)],
             f_init[static_cast<std::size_t>(k)], fv[static_cast<std::size_t>(k)],
             u * std::sqrt(std::max(0.0, scale * cff[static_cast<std::size_t>(k * nf + k)]))});
      }
    }
    jc.motor_inertia = b;
    if (fit) set_friction(o.friction_model, fv.data(), jc);
  }
  const model::RobotModel m1 = initial.with_calibration(s.calibration);
  s.motor_rms_final = rms_cols(motor_residuals(m1, p));
}

// ---------------------------------------------------------------- elasticity
void solve_elasticity(Stages& st) {
  const IdentifyOptions& o = st.o;
  const Prepared& p = st.p;
  const int n = st.initial.dof();
  IdentifySummary& s = st.s;
  bool& all_converged = st.all_converged;
  s.elasticity_done = true;
  s.a_safe = true;
  for (int j = 0; j < n; ++j) {
    auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
    Eigen::VectorXd def = p.raw_theta.col(j) - p.raw_q.col(j);
    Eigen::VectorXd rate = p.raw_dtheta.col(j) - p.raw_dq.col(j);
    Eigen::VectorXd tau = p.raw_tau.col(j);
    double x[3] = {jc.stiffness / 1e3, jc.damping, 0.0};
    ceres::Problem problem;
    problem.AddResidualBlock(new JointCost(&def, &rate, &tau), nullptr, x);
    problem.SetParameterLowerBound(x, 0, 1e-6);
    problem.SetParameterLowerBound(x, 1, 0.0);
    ceres::Solver::Summary cs;
    ceres::Solve(solver_options(o), &problem, &cs);
    st.solved();
    if (cs.termination_type != ceres::CONVERGENCE) all_converged = false;
    const double sigma2 =
        2.0 * cs.final_cost / std::max(1.0, static_cast<double>(def.size()) - 3.0);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> pairs = {{x, x}};
    double c33[9] = {kNaN, 0, 0, 0, kNaN, 0, 0, 0, 0};
    if (cov.Compute(pairs, &problem)) cov.GetCovarianceBlock(x, x, c33);
    ElasticityResult e;
    e.joint = jc.name;
    e.stiffness = 1e3 * x[0];
    e.damping = x[1];
    e.stiffness_sd = 1e3 * std::sqrt(std::max(0.0, sigma2 * c33[0]));
    e.damping_sd = std::sqrt(std::max(0.0, sigma2 * c33[4]));
    // Damping needs the deflection rate to move: without taps the fit sees little of it.
    const double rate_rms =
        std::sqrt(rate.squaredNorm() / std::max<double>(1.0, static_cast<double>(rate.size())));
    if (!(e.damping_sd < 0.5 * std::max(e.damping, 1e-9)) ||
        rate_rms * e.damping <
            3.0 * p.noise_sd_max /
                std::sqrt(std::max<double>(1.0, static_cast<double>(rate.size())))) {
      s.warnings.push_back("joint " + std::to_string(j + 1) + " '" + jc.name +
                           "': damping D is poorly identified (sd " + num(e.damping_sd) +
                           " Nm s/rad): the logs need taps that make the transmission ring");
    }
    s.parameters.push_back({jc.name + ".stiffness", jc.stiffness, e.stiffness, e.stiffness_sd});
    s.parameters.push_back({jc.name + ".damping", jc.damping, e.damping, e.damping_sd});
    jc.stiffness = e.stiffness;
    jc.damping = e.damping;
    const double zeta = e.damping / (2.0 * std::sqrt(e.stiffness * jc.motor_inertia));
    e.attenuation_model =
        zeta < 1.0 ? std::exp(-2.0 * std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta))
                   : 0.0;
    // Measured: successive peak ratios in every tap window where this joint rings above
    // 10 x the sensor noise.
    std::vector<double> ratios;
    const double floor = 10.0 * std::max(p.noise_sd_max, 1e-3);
    for (const SampleMatrix& w : p.tap_windows) {
      const Eigen::VectorXd xj = w.col(j);
      if (xj.cwiseAbs().maxCoeff() < 2.0 * floor) continue;
      const std::vector<double> r = peak_ratios(xj, floor);
      ratios.insert(ratios.end(), r.begin(), r.end());
    }
    e.periods = static_cast<int>(ratios.size());
    if (ratios.empty()) {
      e.attenuation = kNaN;
    } else {
      std::sort(ratios.begin(), ratios.end());
      e.attenuation = ratios[ratios.size() / 2];
      if (!(s.recognizer_a > e.attenuation)) s.a_safe = false;
    }
    s.elasticity.push_back(e);
  }
  if (p.tap_windows.empty()) {
    s.warnings.push_back(
        "no single_tap labels in the logs: the ringing attenuation per period was not measured");
  }
}

}  // namespace

IdentifySummary Identify(const IdentifyOptions& o, const model::RobotModel& initial,
                         std::span<const log::JointLog> logs, const Progress& progress) {
  o.validate();
  const int n = initial.dof();
  IdentifySummary s;
  s.calibration = initial.calibration();
  s.recognizer_a = o.recognizer_a > 0.0 ? o.recognizer_a : 0.99;
  // Motor logs are needed for elasticity and for friction when the side says motor.
  const bool need_motor = o.elasticity || (o.friction && o.friction_side == FrictionSide::motor);
  detail::Prepared p = detail::prepare(o, n, noise_of(initial), logs, need_motor, o.elasticity);
  s.warnings = p.warnings;
  s.samples = p.q.rows();
  s.rate_hz = 1.0 / p.h;
  const FrictionSide side = resolve_side(o, p.has_motor, initial.calibration());
  s.friction_side = side;

  std::vector<bool> moves(static_cast<std::size_t>(n));
  int moving = 0;
  for (int j = 0; j < n; ++j) {
    moves[static_cast<std::size_t>(j)] = p.range(j) >= o.min_range_rad;
    moving += moves[static_cast<std::size_t>(j)] ? 1 : 0;
  }
  if ((o.inertial || o.friction) && moving == 0) {
    throw InputError("identify: no joint moves in the logs (every range < " + num(o.min_range_rad) +
                     " rad): a static log identifies at most the gravity terms, and no friction, "
                     "inertia or motor inertia; record an excitation (dteach synth excitation)");
  }
  if ((o.inertial || o.friction) && s.samples < 100) {
    throw InputError("identify: only " + std::to_string(s.samples) +
                     " contact-free samples after filtering (need >= 100)");
  }
  for (int j = 0; j < n; ++j) {
    if (moves[static_cast<std::size_t>(j)] || !(o.inertial || o.friction)) continue;
    s.warnings.push_back("joint " + std::to_string(j + 1) + " '" + joint_name(initial, j) +
                         "' never moves (range " + num(p.range(j)) + " rad): its friction" +
                         (o.friction && p.has_motor ? " and motor_inertia" : "") +
                         " cannot be identified and keep their initial values");
  }

  const std::unique_ptr<ceres::LossFunction> loss = make_loss(o);
  const int passes = loss ? 4 : 1;  // IRLS passes for a robust loss
  const bool link_friction = o.friction && side == FrictionSide::link;
  Stages st{o, initial, p, moves, loss, passes, s, true, progress};
  // Units of progress: the Ceres solves ahead (IRLS passes of each problem, per joint on the
  // motor side and for the elasticity).
  if (o.inertial || link_friction) {
    const bool shaped = link_friction && o.friction_model != FrictionModel::coulomb_viscous;
    st.total += std::int64_t{passes} * (shaped ? 1 + kMaxShapeRounds : 1);
  }
  // Friction fitted on the link side with motor logs at hand: B still comes from the motor side.
  const bool motor_b = link_friction && p.has_motor;
  if ((o.friction && side == FrictionSide::motor) || motor_b)
    st.total += std::int64_t{passes} * moving;
  if (o.elasticity) st.total += n;
  if (progress) progress(0, st.total);
  if (o.inertial || link_friction) solve_inertial(st, link_friction);
  if (o.friction && side == FrictionSide::motor) solve_motor(st, true);
  if (motor_b) solve_motor(st, false);
  if (o.elasticity) solve_elasticity(st);
  const bool all_converged = st.all_converged;

  s.calibration.source = "dteach identify from " + std::to_string(p.link_logs) +
                         " log(s) starting at: " + initial.calibration().source;
  try {
    s.calibration.validate();
  } catch (const ConfigError& e) {
    throw InputError(std::string("identify: the identified calibration is not valid: ") + e.what());
  }
  s.status =
      all_converged ? IdentifySummary::Status::converged : IdentifySummary::Status::no_convergence;
  s.message = all_converged
                  ? "every problem converged"
                  : "some problem stopped before convergence (iteration limit); see full_report()";
  return s;
}

EvaluationReport evaluate(const IdentifyOptions& o, const model::RobotModel& m,
                          std::span<const log::JointLog> logs) {
  o.validate();
  detail::Prepared p = detail::prepare(o, m.dof(), noise_of(m), logs, false, false);
  EvaluationReport r;
  r.samples = p.q.rows();
  // The motor side balances the measured tau_J; the link side's prediction includes the model's
  // own link-side friction (any friction model), so it is taken off tau_J after.
  if (p.has_motor) r.motor_rms = rms_cols(motor_residuals(m, p));
  p.tau = without_link_friction(p, m.calibration());
  r.tau_rms = rms_cols(link_residuals(m, p, nullptr, model_params(m)));
  // The momentum observer over each link log's contact-free rows (the observer restarts after
  // every excluded stretch, as it would after a contact).
  estimator::Options eo;
  eo.friction = true;  // the link-side share, as the estimator's convention
  estimator::MomentumObserver obs(m, eo);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m.dof());
  long long count = 0;
  for (const log::JointLog& l : logs) {
    if (log::is_motor_log(l.meta)) continue;
    obs.reset();
    bool running = false;
    estimator::Input in{
        .q = JointVector(m.dof()), .dq = JointVector(m.dof()), .tau_J = JointVector(m.dof())};
    for (Eigen::Index k = 0; k < l.size(); ++k) {
      const double t = l.t()(k);
      bool free =
          l.q().row(k).allFinite() && l.dq().row(k).allFinite() && l.tau_J().row(k).allFinite();
      for (const log::Label& lb : l.labels) {
        if (t >= lb.t_start - o.label_margin_s && t <= lb.t_end + o.label_margin_s) free = false;
      }
      if (!free) {
        if (running) obs.reset();
        running = false;
        continue;
      }
      in.t = t;
      in.q = l.q().row(k).transpose();
      in.dq = l.dq().row(k).transpose();
      in.tau_J = l.tau_J().row(k).transpose();
      const JointVector& e = obs.step(in);
      if (running) {
        sum += e.cwiseAbs2();
        ++count;
      }
      running = true;
    }
  }
  r.tau_ext_rms = count > 0 ? Eigen::VectorXd((sum / static_cast<double>(count)).cwiseSqrt())
                            : Eigen::VectorXd::Zero(m.dof());
  return r;
}

}  // namespace dteach::identification
