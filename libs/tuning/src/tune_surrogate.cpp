// The smooth surrogate: each decision of Algorithm 1 as a logistic step of a log-ratio (or of a
// time difference) over a temperature, the receptor joint as a soft arg-max, "the first spike
// over c2 decides" as a product over the spikes in time order (docs/tuning.md, "Surrogate").
//
// Speed without changing a bit of the result: the logarithms of an episode's numbers are taken
// once per solve, the Ceres parameter block holds only the free coordinates (Jets as wide as
// the number of tuned parameters), and all episodes of one evaluation point are computed
// together on the worker pool, each into its own slot, while Ceres still sees one residual block
// per episode in the same order (so its sums, and hence every iterate, are those of a plain
// one-thread autodiff solve).
#include "tune_surrogate.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "dteach/core/types.hpp"

namespace dteach::tuning::detail {

namespace {

/// Time steps are measured in units of this [s] per unit of temperature: at T = 0.1 a step
/// 5 ms wide, half a 100 Hz sample.
constexpr double kTimeScale = 0.05;
/// Logarithms of integrals and valleys that are exactly 0 (a quiet window) [-].
constexpr double kLogFloor = -30.0;
/// Most free coordinates a solve can have (one Jet width each): c1 per joint and a, t1, t2,
/// e_v, e_f. c2_mode decay's a_min / a shares the table: make_space refuses a 22nd free one.
constexpr int kMaxCoords = kMaxJoints + 5;
/// Most coordinates a Space can have, free or fixed: kMaxCoords and decay's log(a_min / a).
constexpr int kMaxAll = kMaxCoords + 1;

double safe_log(double v) { return v > 0.0 ? std::max(std::log(v), kLogFloor) : kLogFloor; }

template <class T>
T step(const T& z) {
  // Saturate far out so that exp() cannot overflow into NaN derivatives.
  if (z < T(-40.0)) return T(0.0) * z;
  if (z > T(40.0)) return T(1.0) + T(0.0) * z;
  return T(1.0) / (T(1.0) + exp(-z));
}

/// The generic step on a Jet in one pass over the derivative: the same operations in the same
/// order as Ceres' operators on `T(1.0) / (T(1.0) + exp(-z))` (negate, exp: e * -v, Jet +:
/// 0 + that, Jet /: (0 - (1 * inv) * that) * inv), so the same bits without the temporaries.
template <int N>
ceres::Jet<double, N> step(const ceres::Jet<double, N>& z) {
  using J = ceres::Jet<double, N>;
  if (z.a < -40.0) return J(0.0) * z;
  if (z.a > 40.0) return J(1.0) + J(0.0) * z;
  const double e = std::exp(-z.a);
  const double inv = 1.0 / (1.0 + e);
  const double value = 1.0 * inv;
  J out;
  out.a = value;
  for (int i = 0; i < N; ++i) out.v[i] = (0.0 - value * (0.0 + e * -z.v[i])) * inv;
  return out;
}

/// An episode with the logarithms of its numbers taken once (they do not depend on x).
struct Prepared {
  struct Spike {
    double log_peak = 0.0;
    double log_valley = 0.0;
    double t_v = 0.0;  ///< [s]
  };
  double log_int_v = 0.0;
  double log_int_f = 0.0;
  std::vector<double> log_p1;      ///< per joint
  std::vector<Spike> spikes;       ///< joint after joint, each in time order
  std::vector<std::size_t> first;  ///< spikes of joint i: [first[i], first[i + 1])
  bool positive = false;
  double weight = 1.0;  ///< sqrt of the residual weight
};

Prepared prepare(const Episode& e, int dof, double weight) {
  Prepared p;
  p.log_int_v = safe_log(e.int_v);
  p.log_int_f = safe_log(e.int_f);
  p.positive = e.positive;
  p.weight = weight;
  p.first.push_back(0);
  for (int i = 0; i < dof; ++i) {
    const auto u = static_cast<std::size_t>(i);
    p.log_p1.push_back(safe_log(e.p1[u]));
    for (const Spike& s : e.spikes[u]) {
      p.spikes.push_back({safe_log(s.peak), safe_log(s.valley), s.t_v});
    }
    p.first.push_back(p.spikes.size());
  }
  return p;
}

/// c2_mode decay's second threshold, log(c2 / p1) = log a + smax(log(a_min / a), -t_v / tau_r)
/// with the smooth maximum smax(u, v) = max + temp log(1 + exp(-|u - v| / temp)) (within
/// temp ln 2 of the recognizer's max(a_min, a exp(-t_v / tau_r)), equal as temp -> 0).
template <class T>
T decay_log_scale(const T& log_a, const T& log_ratio, double t_v, double tau_r, double temp) {
  using std::log;  // hides the namespace dteach::log; Jets find ceres::log by ADL
  const T v = T(-t_v / tau_r);
  const T d = log_ratio - v;
  if (d > T(0.0)) return log_a + log_ratio + T(temp) * log(T(1.0) + exp(-d / temp));
  return log_a + v + T(temp) * log(T(1.0) + exp(d / temp));
}

/// Acceptance of one episode: see the file comment. x = [log c1 (dof), log a, t1, t2, log e_v,
/// log e_f] and, when tau_r > 0 (c2_mode decay), log(a_min / a).
template <class T>
T accept(const Prepared& e, const T* x, int dof, double temp, double log_dip, double tau_r) {
  const T& log_a = x[dof];
  const T& t1 = x[dof + 1];
  const T& t2 = x[dof + 2];
  const T& log_ev = x[dof + 3];
  const T& log_ef = x[dof + 4];
  const T pre = step((log_ev - T(e.log_int_v)) / temp) * step((log_ef - T(e.log_int_f)) / temp);
  // Soft arg-max of the log-ratios log(p1_i / c1_i).
  T r_max = T(e.log_p1[0]) - x[0];
  for (int i = 1; i < dof; ++i) {
    const T r = T(e.log_p1[static_cast<std::size_t>(i)]) - x[i];
    if (r > r_max) r_max = r;
  }
  T w_sum = T(0.0);
  T acc = T(0.0);
  const double tt = temp * kTimeScale;
  for (int i = 0; i < dof; ++i) {
    const auto u = static_cast<std::size_t>(i);
    const double log_p1 = e.log_p1[u];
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
    for (std::size_t k = e.first[u]; k < e.first[u + 1]; ++k) {
      const Prepared::Spike& s = e.spikes[k];
      const double lp = s.log_peak;
      const T dipped = step((log_dc1 - T(s.log_valley)) / temp);
      // The paper's c2 = a p1 as it always was; decay mode's c2 follows the spike's t_v.
      const T over =
          tau_r > 0.0
              ? step((T(lp) - T(log_p1) - decay_log_scale(log_a, x[dof + 5], s.t_v, tau_r, temp)) /
                     temp) *
                    step((T(lp) - log_dc1) / temp)
              : step((T(lp) - log_c2) / temp) * step((T(lp) - log_dc1) / temp);
      const T hit = dipped * over;
      const T in_window = step((T(s.t_v) - t1) / tt) * step((t2 - T(s.t_v)) / tt);
      second += none_yet * hit * in_window;
      none_yet *= T(1.0) - hit;
    }
    acc += w * first * second;
  }
  return pre * acc / w_sum;
}

template <class T>
T episode_residual(const Prepared& e, const T* x, int dof, double temp, double log_dip,
                   double tau_r) {
  const T a = accept(e, x, dof, temp, log_dip, tau_r);
  return e.positive ? T(e.weight) * (T(1.0) - a) : T(e.weight) * a;
}

/// Where the free coordinates (the parameter block Ceres sees) sit among all coordinates.
struct Layout {
  int n = 0;                   ///< all coordinates
  std::vector<int> free;       ///< coordinate of free slot k
  std::vector<double> values;  ///< all coordinates at the start (the fixed ones stay there)
  /// c2_mode decay with a held a_min: its coordinate log(a_min / a) follows a (-1: not held)
  int floor_coord = -1;
  double log_a_min = 0.0;
  int a_coord = 0;

  /// A held floor is a constant a_min, so its ratio coordinate is log a_min - log a.
  template <class T>
  void held_floor(std::array<T, kMaxAll>& out) const {
    if (floor_coord < 0) return;
    out[static_cast<std::size_t>(floor_coord)] =
        T(log_a_min) - out[static_cast<std::size_t>(a_coord)];
  }

  /// All coordinates as T: the fixed ones constant, free slot k the k-th derivative direction.
  template <class T, class In, class Make>
  void expand(const In* xfree, std::array<T, kMaxAll>& out, Make make) const {
    for (int c = 0; c < n; ++c)
      out[static_cast<std::size_t>(c)] = T(values[static_cast<std::size_t>(c)]);
    for (std::size_t k = 0; k < free.size(); ++k) {
      out[static_cast<std::size_t>(free[k])] = make(xfree[k], static_cast<int>(k));
    }
  }
};

/// Residuals (and Jacobian rows) of every episode at one point, computed together on the pool.
/// Residual-only and Jacobian evaluations are cached apart, because autodiff's value of a Jet is
/// not always the bits of the plain double evaluation (a Jet divides by multiplying with the
/// inverse); each Ceres request gets exactly what per-episode autodiff would have given it.
template <int N>
class Batch {
 public:
  Batch(std::vector<Prepared> episodes, const Layout& layout, int dof, double temp, double log_dip,
        double tau_r, WorkerPool* pool)
      : episodes_(std::move(episodes)),
        layout_(layout),
        dof_(dof),
        temp_(temp),
        log_dip_(log_dip),
        tau_r_(tau_r),
        pool_(pool) {
    values_.resize(episodes_.size());
    jac_values_.resize(episodes_.size());
    jac_.resize(episodes_.size() * N);
  }

  /// The residual of episode `e` at `x` (free coordinates); with `jets` (Ceres asked for
  /// Jacobians) the autodiff value and its Jacobian row into `jac` if not null.
  void get(const double* x, std::size_t e, double* residual, bool jets, double* jac) {
    if (!jets) {
      if (!same(x, value_x_)) compute_values(x);
      *residual = values_[e];
    } else {
      if (!same(x, jac_x_)) compute_jacobians(x);
      *residual = jac_values_[e];
      if (jac != nullptr) std::copy_n(jac_.begin() + static_cast<std::ptrdiff_t>(e * N), N, jac);
    }
  }

 private:
  static bool same(const double* x, const std::vector<double>& cached) {
    return !cached.empty() && std::equal(cached.begin(), cached.end(), x);
  }

  void run(const std::function<void(std::size_t)>& fn) {
    if (pool_ != nullptr) {
      pool_->run(episodes_.size(), fn);
    } else {
      for (std::size_t i = 0; i < episodes_.size(); ++i) fn(i);
    }
  }

  void compute_values(const double* x) {
    value_x_.assign(x, x + N);
    std::array<double, kMaxAll> full{};
    layout_.expand(x, full, [](double v, int) { return v; });
    layout_.held_floor(full);
    run([&](std::size_t e) {
      values_[e] = episode_residual(episodes_[e], full.data(), dof_, temp_, log_dip_, tau_r_);
    });
  }

  void compute_jacobians(const double* x) {
    using J = ceres::Jet<double, N>;
    jac_x_.assign(x, x + N);
    std::array<J, kMaxAll> full{};
    layout_.expand(x, full, [](double v, int k) { return J(v, k); });
    layout_.held_floor(full);
    run([&](std::size_t e) {
      const J r = episode_residual(episodes_[e], full.data(), dof_, temp_, log_dip_, tau_r_);
      jac_values_[e] = r.a;
      for (int k = 0; k < N; ++k) jac_[e * N + static_cast<std::size_t>(k)] = r.v[k];
    });
  }

  std::vector<Prepared> episodes_;
  const Layout& layout_;
  int dof_;
  double temp_, log_dip_;
  double tau_r_;  ///< c2_mode decay's ringing time constant [s]; 0 = constant mode
  WorkerPool* pool_;
  std::vector<double> value_x_, jac_x_;
  std::vector<double> values_, jac_values_, jac_;
};

/// One episode's residual block: served from the batch.
template <int N>
class EpisodeCost final : public ceres::CostFunction {
 public:
  EpisodeCost(Batch<N>* batch, std::size_t e) : batch_(batch), e_(e) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(N);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    batch_->get(parameters[0], e_, residuals, jacobians != nullptr,
                jacobians != nullptr ? jacobians[0] : nullptr);
    return true;
  }

 private:
  Batch<N>* batch_;
  std::size_t e_;
};

/// The pull towards the prior, over the free coordinates (the fixed ones are constants).
template <int N>
struct PriorResidual {
  const Layout* layout;
  std::vector<double> origin;
  std::vector<double> scale;  // per coordinate: residual = (x - origin) / scale
  int dof;
  double shape_scale;  // c1's shape: deviation of log c1_i from their mean, against the prior's
  template <class T>
  bool operator()(const T* xfree, T* residual) const {
    std::array<T, kMaxAll> full{};
    layout->expand(xfree, full, [](const T& v, int) { return v; });
    const T* x = full.data();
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
      residual[i + 1] =
          ((x[i] - mean) - T(origin[static_cast<std::size_t>(i)] - mean0)) / T(shape_scale);
    }
    for (std::size_t i = static_cast<std::size_t>(dof); i < origin.size(); ++i) {
      residual[i + 1] = (x[i] - T(origin[i])) / T(scale[i]);
    }
    return true;
  }
};

/// Ends the solve at the first iterate near one of the points (Ceres writes every iterate into
/// the parameter block: update_state_every_iteration).
class StopNear final : public ceres::IterationCallback {
 public:
  StopNear(const double* xfree, const Layout& layout, const Space& space,
           const SurrogateOptions& options, int* hit)
      : xfree_(xfree), layout_(layout), space_(space), options_(options), hit_(hit) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
    std::vector<double> x = layout_.values;
    for (std::size_t k = 0; k < layout_.free.size(); ++k) {
      x[static_cast<std::size_t>(layout_.free[k])] = xfree_[k];
    }
    for (std::size_t i = 0; i < options_.stop_near.size(); ++i) {
      if (near(x, options_.stop_near[i], space_, options_.temperature, options_.near_tolerance)) {
        *hit_ = static_cast<int>(i);
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const double* xfree_;
  const Layout& layout_;
  const Space& space_;
  const SurrogateOptions& options_;
  int* hit_;
};

template <int N>
SolveResult solve_width(const EpisodeSet& episodes, const Space& space, std::vector<double> x0,
                        const SurrogateOptions& options) {
  const int n = space.size();
  Layout layout;
  layout.n = n;
  layout.values = x0;
  for (int c = 0; c < n; ++c) {
    if (!space.fixed[static_cast<std::size_t>(c)]) layout.free.push_back(c);
  }
  if (space.decay && space.fixed[static_cast<std::size_t>(space.dof + 5)]) {
    layout.floor_coord = space.dof + 5;
    layout.a_coord = space.dof;
    const auto fc = static_cast<std::size_t>(space.dof + 5);
    const auto ac = static_cast<std::size_t>(space.dof);
    layout.log_a_min = space.origin[fc] + space.origin[ac];  // log(a_min / a) + log a
  }
  std::vector<double> xfree;
  for (int c : layout.free) xfree.push_back(x0[static_cast<std::size_t>(c)]);
  const double log_dip = std::log(options.dip);
  std::vector<Prepared> prepared;
  prepared.reserve(episodes.episodes.size());
  for (const Episode& e : episodes.episodes) {
    const double w = (!e.positive && e.locked) ? std::sqrt(options.fa_weight) : 1.0;
    prepared.push_back(prepare(e, space.dof, w));
  }
  const std::size_t count = prepared.size();
  // Declared before the problem, which holds pointers into it.
  Batch<N> batch(std::move(prepared), layout, space.dof, options.temperature, log_dip,
                 space.decay ? options.tau_r : 0.0, options.pool);
  ceres::Problem::Options popt;
  ceres::Problem problem(popt);
  double* x = xfree.data();
  problem.AddParameterBlock(x, N);
  for (std::size_t e = 0; e < count; ++e) {
    problem.AddResidualBlock(new EpisodeCost<N>(&batch, e), nullptr, x);
  }
  if (options.prior_weight > 0.0 || options.shape_weight > 0.0) {
    std::vector<double> scale(static_cast<std::size_t>(n),
                              1.0 / std::sqrt(std::max(options.prior_weight, 1e-300)));
    // t1 and t2 in units of 0.1 s, the width of the human range.
    scale[static_cast<std::size_t>(space.dof + 1)] *= 0.1;
    scale[static_cast<std::size_t>(space.dof + 2)] *= 0.1;
    auto* cost = new ceres::AutoDiffCostFunction<PriorResidual<N>, ceres::DYNAMIC, N>(
        new PriorResidual<N>{&layout, space.origin, scale, space.dof,
                             1.0 / std::sqrt(options.shape_weight)},
        n + 1);
    problem.AddResidualBlock(cost, nullptr, x);
  }
  for (int k = 0; k < N; ++k) {
    const auto c = static_cast<std::size_t>(layout.free[static_cast<std::size_t>(k)]);
    problem.SetParameterLowerBound(x, k, space.lower[c]);
    problem.SetParameterUpperBound(x, k, space.upper[c]);
  }
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_QR;
  sopt.minimizer_type = ceres::TRUST_REGION;
  sopt.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  sopt.max_num_iterations = options.max_iterations;
  sopt.num_threads = 1;  // our own pool evaluates; Ceres' sums stay in block order
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  sopt.function_tolerance = 1e-9;
  sopt.gradient_tolerance = 1e-12;
  sopt.parameter_tolerance = 1e-10;
  int hit = -1;
  StopNear stop(x, layout, space, options, &hit);
  if (!options.stop_near.empty() && options.near_tolerance > 0.0) {
    sopt.update_state_every_iteration = true;
    sopt.callbacks.push_back(&stop);
  }
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);
  SolveResult r;
  r.stopped_near = hit;
  r.x = std::move(x0);
  for (int k = 0; k < N; ++k) {
    r.x[static_cast<std::size_t>(layout.free[static_cast<std::size_t>(k)])] =
        xfree[static_cast<std::size_t>(k)];
  }
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size());
  return r;
}

using SolveFn = SolveResult (*)(const EpisodeSet&, const Space&, std::vector<double>,
                                const SurrogateOptions&);

template <int... W>
constexpr std::array<SolveFn, sizeof...(W)> widths(std::integer_sequence<int, W...>) {
  return {&solve_width<W + 1>...};
}

/// solve_width<N> for every possible number of free coordinates, 1..kMaxCoords.
constexpr auto kSolvers = widths(std::make_integer_sequence<int, kMaxCoords>{});

}  // namespace

bool near(std::span<const double> x, std::span<const double> y, const Space& space,
          double temperature, double tolerance) {
  if (!(tolerance > 0.0)) return false;
  const auto t1 = static_cast<std::size_t>(space.dof + 1);
  const auto t2 = static_cast<std::size_t>(space.dof + 2);
  for (std::size_t c = 0; c < static_cast<std::size_t>(space.size()); ++c) {
    if (space.fixed[c]) continue;
    const double width = (c == t1 || c == t2) ? temperature * kTimeScale : temperature;
    if (!(std::fabs(x[c] - y[c]) <= tolerance * width)) return false;
  }
  return true;
}

double accept_probability(const Episode& e, std::span<const double> x, int dof, double temperature,
                          double dip, double tau_r) {
  return accept(prepare(e, dof, 1.0), x.data(), dof, temperature, std::log(dip), tau_r);
}

SolveResult solve(const EpisodeSet& episodes, const Space& space, std::vector<double> x0,
                  const SurrogateOptions& options) {
  const int m = space.free_count();
  if (m < 1 || m > kMaxCoords) {
    throw std::logic_error("tuning: " + std::to_string(m) + " free coordinates");
  }
  return kSolvers[static_cast<std::size_t>(m - 1)](episodes, space, std::move(x0), options);
}

}  // namespace dteach::tuning::detail
