// The smooth surrogate: each decision of Algorithm 1 as a logistic step of a log-ratio (or of a
// time difference) over a temperature, the receptor joint as a soft arg-max, "the first spike
// over c2 decides" as a product over the spikes in time order (docs/tuning.md, "Surrogate").
#include "tune_surrogate.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace dteach::tuning::detail {

namespace {

/// Time steps are measured in units of this [s] per unit of temperature: at T = 0.1 a step
/// 5 ms wide, half a 100 Hz sample.
constexpr double kTimeScale = 0.05;
/// Logarithms of integrals and valleys that are exactly 0 (a quiet window) [-].
constexpr double kLogFloor = -30.0;

double safe_log(double v) { return v > 0.0 ? std::max(std::log(v), kLogFloor) : kLogFloor; }

template <class T>
T step(const T& z) {
  // Saturate far out so that exp() cannot overflow into NaN derivatives.
  if (z < T(-40.0)) return T(0.0) * z;
  if (z > T(40.0)) return T(1.0) + T(0.0) * z;
  return T(1.0) / (T(1.0) + exp(-z));
}

/// Acceptance of one episode: see the file comment. x = [log c1 (dof), log a, t1, t2, log e_v,
/// log e_f].
template <class T>
T accept(const Episode& e, const T* x, int dof, double temp, double log_dip) {
  const T& log_a = x[dof];
  const T& t1 = x[dof + 1];
  const T& t2 = x[dof + 2];
  const T& log_ev = x[dof + 3];
  const T& log_ef = x[dof + 4];
  const T pre = step((log_ev - T(safe_log(e.int_v))) / temp) *
                step((log_ef - T(safe_log(e.int_f))) / temp);
  // Soft arg-max of the log-ratios log(p1_i / c1_i).
  T r_max = T(safe_log(e.p1[0])) - x[0];
  for (int i = 1; i < dof; ++i) {
    const T r = T(safe_log(e.p1[static_cast<std::size_t>(i)])) - x[i];
    if (r > r_max) r_max = r;
  }
  T w_sum = T(0.0);
  T acc = T(0.0);
  const double tt = temp * kTimeScale;
  for (int i = 0; i < dof; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double log_p1 = safe_log(e.p1[u]);
    const T r = T(log_p1) - x[i];
    const T w = exp((r - r_max) / temp);
    w_sum += w;
    const T first = step(r / temp);
    // The first spike over max(c2, dip c1) that follows a dip decides: inside (t1, t2) it is a
    // recognition, before t1 a too_early rejection; after t2 nothing counts.
    T none_yet = T(1.0);
    T second = T(0.0);
    const T log_c2 = log_a + T(log_p1);
    const T log_dc1 = T(log_dip) + x[i];
    for (const Spike& s : e.spikes[u]) {
      const double lp = safe_log(s.peak);
      const T dipped = step((log_dc1 - T(safe_log(s.valley))) / temp);
      const T over = step((T(lp) - log_c2) / temp) * step((T(lp) - log_dc1) / temp);
      const T hit = dipped * over;
      const T in_window = step((T(s.t_v) - t1) / tt) * step((t2 - T(s.t_v)) / tt);
      second += none_yet * hit * in_window;
      none_yet *= T(1.0) - hit;
    }
    acc += w * first * second;
  }
  return pre * acc / w_sum;
}

struct EpisodeResidual {
  const Episode* e;
  int dof;
  double temp;
  double log_dip;
  double weight;  // sqrt of the residual weight
  template <class T>
  bool operator()(T const* const* params, T* residual) const {
    const T a = accept(*e, params[0], dof, temp, log_dip);
    residual[0] = e->positive ? T(weight) * (T(1.0) - a) : T(weight) * a;
    return true;
  }
};

struct PriorResidual {
  std::vector<double> origin;
  std::vector<double> scale;  // per coordinate: residual = (x - origin) / scale
  int dof;
  double shape_scale;  // c1's shape: deviation of log c1_i from their mean, against the prior's
  template <class T>
  bool operator()(T const* const* params, T* residual) const {
    const T* x = params[0];
    // c1 as one common scale (weak pull) and a shape (strong pull): joints that saw few taps
    // follow the others instead of staying where the prior put them.
    T mean = T(0.0);
    double mean0 = 0.0;
    for (int i = 0; i < dof; ++i) {
      mean += x[i];
      mean0 += origin[static_cast<std::size_t>(i)];
    }
    mean /= T(dof);
    mean0 /= dof;
    residual[0] = (mean - T(mean0)) / T(scale[0]);
    for (int i = 0; i < dof; ++i) {
      residual[i + 1] = ((x[i] - mean) - T(origin[static_cast<std::size_t>(i)] - mean0)) / T(shape_scale);
    }
    for (std::size_t i = static_cast<std::size_t>(dof); i < origin.size(); ++i) {
      residual[i + 1] = (x[i] - T(origin[i])) / T(scale[i]);
    }
    return true;
  }
};

}  // namespace

double accept_probability(const Episode& e, std::span<const double> x, int dof, double temperature,
                          double dip) {
  return accept(e, x.data(), dof, temperature, std::log(dip));
}

SolveResult solve(const EpisodeSet& episodes, const Space& space, std::vector<double> x0,
                  const SurrogateOptions& options) {
  const int n = space.size();
  ceres::Problem::Options popt;
  ceres::Problem problem(popt);
  double* x = x0.data();
  problem.AddParameterBlock(x, n);
  const double log_dip = std::log(options.dip);
  for (const Episode& e : episodes.episodes) {
    const double w = (!e.positive && e.locked) ? std::sqrt(options.fa_weight) : 1.0;
    auto* cost = new ceres::DynamicAutoDiffCostFunction<EpisodeResidual, 16>(
        new EpisodeResidual{&e, space.dof, options.temperature, log_dip, w});
    cost->AddParameterBlock(n);
    cost->SetNumResiduals(1);
    problem.AddResidualBlock(cost, nullptr, x);
  }
  if (options.prior_weight > 0.0 || options.shape_weight > 0.0) {
    std::vector<double> scale(static_cast<std::size_t>(n), 1.0 / std::sqrt(std::max(options.prior_weight, 1e-300)));
    // t1 and t2 in units of 0.1 s, the width of the human range.
    scale[static_cast<std::size_t>(space.dof + 1)] *= 0.1;
    scale[static_cast<std::size_t>(space.dof + 2)] *= 0.1;
    auto* cost = new ceres::DynamicAutoDiffCostFunction<PriorResidual, 16>(new PriorResidual{
        space.origin, scale, space.dof, 1.0 / std::sqrt(options.shape_weight)});
    cost->AddParameterBlock(n);
    cost->SetNumResiduals(n + 1);
    problem.AddResidualBlock(cost, nullptr, x);
  }
  std::vector<int> constant;
  for (int i = 0; i < n; ++i) {
    if (space.fixed[static_cast<std::size_t>(i)]) constant.push_back(i);
  }
  if (!constant.empty()) problem.SetManifold(x, new ceres::SubsetManifold(n, constant));
  for (int i = 0; i < n; ++i) {
    if (space.fixed[static_cast<std::size_t>(i)]) continue;
    problem.SetParameterLowerBound(x, i, space.lower[static_cast<std::size_t>(i)]);
    problem.SetParameterUpperBound(x, i, space.upper[static_cast<std::size_t>(i)]);
  }
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_QR;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.max_num_iterations = options.max_iterations;
  sopt.num_threads = 1;
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  sopt.function_tolerance = 1e-9;
  sopt.gradient_tolerance = 1e-12;
  sopt.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);
  SolveResult r;
  r.x = std::move(x0);
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size());
  return r;
}

}  // namespace dteach::tuning::detail
