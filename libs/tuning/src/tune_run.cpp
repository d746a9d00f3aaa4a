// Tune(): the starts annealed in step, one temperature at a time, duplicates dropped after each
// temperature, every stage re-scored exactly; the surrogate's episodes evaluated on all threads
// (docs/tuning.md, "Solve, anneal, re-score", "Duplicate starts", "Threads").
#include "tune_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/random.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_episodes.hpp"
#include "tune_margin.hpp"
#include "tune_parallel.hpp"
#include "tune_surrogate.hpp"
#include "tune_window.hpp"

namespace dteach::tuning {

namespace detail {

bool same_counts(const Metrics& a, const Metrics& b) {
  return a.total.tp == b.total.tp && a.total.fp == b.total.fp && a.total.fn == b.total.fn &&
         a.fa_locked == b.fa_locked;
}

bool same_point(const StartState& a, const StartState& b, const Space& space, double temperature,
                double tolerance) {
  if (!same_counts(a.last, b.last)) return false;
  return near(a.x, b.x, space, temperature, tolerance);
}

std::vector<std::size_t> merge_duplicates(std::span<const StartState> states, const Space& space,
                                          double temperature, double tolerance) {
  std::vector<std::size_t> into(states.size());
  std::vector<std::size_t> kept;  // indices of the states that go on, in start order
  for (std::size_t j = 0; j < states.size(); ++j) {
    into[j] = j;
    bool merged = false;
    for (std::size_t& k : kept) {
      if (!same_point(states[k], states[j], space, temperature, tolerance)) continue;
      if (better(states[j].incumbent, states[k].incumbent)) {
        into[k] = j;  // the later start has the better incumbent: it goes on instead
        for (std::size_t& i : into) {
          if (i == k) i = j;
        }
        k = j;
      } else {
        into[j] = k;
      }
      merged = true;
      break;
    }
    if (!merged) kept.push_back(j);
  }
  return into;
}

}  // namespace detail

namespace {

/// One start's path through the temperatures.
struct StartRun {
  std::vector<double> x;
  std::vector<Stage> stages;
  Metrics incumbent;
  bool alive = true;
};

}  // namespace

TuneSummary Tune(const TuneOptions& options, const TuneData& data, const Progress& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  options.validate();
  if (data.logs.empty()) throw InputError("tune: no logs given");
  const int dof = data.logs.front().log.dof();
  for (const auto& e : data.logs) {
    if (e.log.dof() != dof) {
      throw InputError("tune: file '" + e.file + "', log '" + e.name + "': has " +
                       std::to_string(e.log.dof()) + " joints, the first log " +
                       std::to_string(dof));
    }
    log::LogHeader h;
    h.ref.file = e.file;
    h.ref.log = e.name;
    h.meta = e.log.meta;
    h.layout = e.log.layout;
    // A prior s the window search replaces (it searches s_range) is not what recognizes: the
    // widest window searched is checked in its place.
    recognizer::Params checked = options.prior;
    if (options.tune_window && !detail::is_fixed(options, "s")) checked.s = options.s_range.hi;
    scoring::require_recognizable(h, checked);
  }
  long long taps = 0;
  for (const auto& e : data.logs) {
    for (const auto& l : e.log.labels) taps += l.kind == log::LabelKind::double_tap ? 1 : 0;
  }
  if (taps == 0) {
    throw InputError("tune: the " + std::to_string(data.logs.size()) +
                     " logs have no double_tap label: nothing to tune towards");
  }
  const Space space = make_space(options, dof);
  const Split split = make_split(data.logs.size(), options.val_fraction, options.seed);

  TuneSummary sum;
  sum.options = options;
  for (std::size_t i : split.train)
    sum.train_logs.push_back(data.logs[i].file + ":" + data.logs[i].name);
  for (std::size_t i : split.val)
    sum.val_logs.push_back(data.logs[i].file + ":" + data.logs[i].name);

  std::vector<log::JointLog> train_logs;
  long long train_taps = 0;
  for (std::size_t i : split.train) {
    train_logs.push_back(data.logs[i].log);
    for (const auto& l : data.logs[i].log.labels) {
      train_taps += l.kind == log::LabelKind::double_tap ? 1 : 0;
    }
  }
  if (train_taps == 0) {
    throw InputError("tune: the training split (" + std::to_string(split.train.size()) +
                     " logs) has no double_tap label; use another --seed or --val");
  }

  EpisodeOptions eo;
  eo.c1_floor.resize(static_cast<std::size_t>(dof));
  for (int i = 0; i < dof; ++i)
    eo.c1_floor[static_cast<std::size_t>(i)] = std::exp(space.lower[static_cast<std::size_t>(i)]);
  if (space.fixed[0])
    eo.c1_floor = detail::fixed_prior(options).c1;  // c1 held: no need to relax it
  // Spikes are recorded up to the largest t2 the search can reach (+ 50 ms): the fixed t2 when
  // it is held, else the top of its box.
  const auto t2i = static_cast<std::size_t>(dof + 2);
  eo.horizon_s = (space.fixed[t2i] ? detail::fixed_prior(options).t2 : space.upper[t2i]) + 0.05;
  eo.s = options.prior.s;
  eo.tol = options.score.tol;
  const EpisodeSet episodes = extract_episodes(train_logs, eo);
  sum.episodes = static_cast<long long>(episodes.episodes.size());
  sum.positive_episodes = episodes.positives();
  sum.unreachable_double_taps = episodes.unreachable;
  if (episodes.episodes.empty() || episodes.positives() == 0) {
    throw InputError(
        "tune: no candidate episode " +
        std::string(episodes.episodes.empty() ? "at all" : "inside a double_tap label") +
        " in the training split: every |tau_ext| stays under c1 / c1_factor");
  }

  // The baseline candidate (and the report's "before") is the prior with the fixed values
  // applied: the tuned result must honour the fixes whatever wins.
  // The baseline candidate (and the report's "before") is the prior with the fixed values
  // applied: the tuned result must honour the fixes whatever wins.
  const recognizer::Params base = detail::fixed_prior(options);
  sum.prior_train = evaluate(data, split.train, base, options);
  sum.exact_evaluations = 1;

  const int threads = options.threads > 0
                          ? options.threads
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  detail::WorkerPool pool(threads);
  // Only dip and s free (everything else fixed): no surrogate solve, the grid stage alone.
  const std::size_t temperatures = space.free_count() > 0 ? options.temperatures.size() : 0;
  const auto temps = static_cast<std::int64_t>(temperatures);
  std::int64_t solves = static_cast<std::int64_t>(options.starts) * temps;
  std::int64_t done = 0;
  if (progress) progress(0, solves);

  std::vector<StartRun> runs(static_cast<std::size_t>(options.starts));
  for (int start = 0; start < options.starts; ++start) {
    std::vector<double>& x = runs[static_cast<std::size_t>(start)].x;
    x = space.origin;
    if (start > 0) {
      Rng rng = Rng::stream(options.seed, 0x7475 + static_cast<std::uint64_t>(start), 2);
      for (std::size_t i = 0; i < x.size(); ++i) {
        const double u = rng.uniform();
        if (!space.fixed[i]) x[i] = space.lower[i] + u * (space.upper[i] - space.lower[i]);
      }
    }
    for (std::size_t i = 0; i < x.size(); ++i) {
      if (!space.fixed[i]) x[i] = std::clamp(x[i], space.lower[i], space.upper[i]);
    }
  }
  // The starts go through the temperatures in step, so that after each one the duplicates can
  // be dropped: a start's stages depend only on its own path, so this order gives every stage
  // the bits it had when the starts ran one after the other.
  for (std::size_t k = 0; k < temperatures; ++k) {
    const double temp = options.temperatures[k];
    std::vector<detail::StartState> states;
    std::vector<std::size_t> alive;
    for (std::size_t s = 0; s < runs.size(); ++s) {
      StartRun& run = runs[s];
      if (!run.alive) continue;
      detail::SurrogateOptions so;
      so.temperature = temp;
      so.fa_weight = options.fa_weight;
      so.prior_weight = options.prior_weight;
      so.shape_weight = options.shape_weight;
      so.dip = options.prior.dip;
      so.tau_r = options.prior.tau_r;  // held fixed: c2_mode decay follows the prior's ringing
      so.max_iterations = options.max_iterations;
      so.pool = &pool;
      // A start that reaches the point where an earlier one converged at this temperature stops
      // there (it is about to be dropped); not after the last temperature (nothing to save).
      std::vector<const detail::StartState*> converged;
      if (k + 1 < options.temperatures.size()) {
        for (const auto& st : states) {
          if (st.converged) {
            converged.push_back(&st);
            so.stop_near.push_back(st.x);
          }
        }
        so.near_tolerance = options.dedup_tolerance;
      }
      detail::SolveResult r = detail::solve(episodes, space, run.x, so);
      Stage st;
      st.start = static_cast<int>(s);
      st.temperature = temp;
      st.surrogate_initial = r.initial_cost;
      st.surrogate_final = r.final_cost;
      st.iterations = r.iterations;
      st.params = space.to_params(r.x, base);
      st.train = evaluate(data, split.train, st.params, options);
      ++sum.exact_evaluations;
      if (r.stopped_near >= 0 &&
          !detail::same_counts(st.train,
                               converged[static_cast<std::size_t>(r.stopped_near)]->last)) {
        // Near that point but another exact result: not a duplicate, so finish the solve.
        detail::SurrogateOptions rest = so;
        rest.stop_near.clear();
        const detail::SolveResult r2 = detail::solve(episodes, space, r.x, rest);
        st.surrogate_final = r2.final_cost;
        st.iterations += r2.iterations;
        r = r2;
        st.params = space.to_params(r.x, base);
        st.train = evaluate(data, split.train, st.params, options);
        ++sum.exact_evaluations;
      }
      run.x = r.x;
      if (run.stages.empty() || better(st.train, run.incumbent)) run.incumbent = st.train;
      states.push_back({static_cast<int>(s), run.x, st.train, run.incumbent, r.stopped_near < 0});
      alive.push_back(s);
      run.stages.push_back(std::move(st));
      if (progress) progress(++done, solves);
    }
    if (k + 1 == options.temperatures.size()) break;  // nothing left to save
    const std::vector<std::size_t> into =
        detail::merge_duplicates(states, space, temp, options.dedup_tolerance);
    for (std::size_t j = 0; j < into.size(); ++j) {
      if (into[j] == j) continue;
      runs[alive[j]].alive = false;
      sum.dropped.push_back({static_cast<int>(alive[j]), temp, static_cast<int>(alive[into[j]])});
      solves -= temps - static_cast<std::int64_t>(k) - 1;
    }
  }
  if (progress) progress(done, solves);

  // Reduced in start order, each start's stages in temperature order (never in the order they
  // finished): the first strictly better exact result wins, as when the starts ran in turn.
  recognizer::Params best = base;
  Metrics best_m = sum.prior_train;
  for (StartRun& run : runs) {
    for (Stage& st : run.stages) {
      if (better(st.train, best_m)) {
        best_m = st.train;
        best = st.params;
      }
      sum.stages.push_back(std::move(st));
    }
  }
  const detail::ExactEvaluation exact = [&](const recognizer::Params& p) {
    return evaluate(data, split.train, p, options);
  };
  const detail::WindowGrid grid =
      detail::make_window_grid(options, base, detail::sample_period(train_logs));
  if (grid.s_free || grid.dip_free) {
    // dip and s on a grid of exact evaluations from the surrogate's best (docs/tuning.md, "dip
    // and s"): before the margin stage, which then centres the others at the chosen window.
    const detail::WindowResult wr =
        detail::search_window(options, grid, best, best_m, exact, options.margin,
                              better(best_m, sum.prior_train));
    sum.window_applied = true;
    sum.window_before = best_m;
    sum.window_evaluations = wr.evaluations;
    best = wr.params;
    best_m = wr.metrics;
  }
  sum.status = best == base ? Status::no_improvement : Status::ok;
  if (options.margin && sum.status == Status::ok) {
    // Moves the thresholds off the edge of the training optimum (docs/tuning.md, "Safe margin");
    // exact evaluations on the training split only, in a fixed order on this thread.
    detail::MarginOptions mo;
    mo.fraction = options.margin_fraction;
    mo.rounds = options.margin_rounds;
    const detail::MarginResult mr = detail::centre_thresholds(space, best, best_m, exact, mo);
    sum.margin_applied = true;
    sum.margin_before = best_m;
    sum.margins = mr.margins;
    sum.margin_evaluations = mr.evaluations;
    best = mr.params;
    best_m = mr.metrics;
    if (sum.window_applied) {
      // dip and s at the final point, "before" being the prior's (the grid stage moved them).
      for (ThresholdMargin& m :
           detail::window_margins(options, grid, best, best_m, exact, sum.margin_evaluations)) {
        m.before = m.name == "s" ? base.s : base.dip;
        sum.margins.push_back(std::move(m));
      }
    }
  }
  sum.tuned = best;
  sum.tuned_train = best_m;
  sum.prior_val = evaluate(data, split.val, base, options);
  sum.tuned_val = evaluate(data, split.val, best, options);
  sum.message = sum.status == Status::ok
                    ? "tuned: training cost " + format_shortest(sum.prior_train.cost) + " -> " +
                          format_shortest(best_m.cost)
                    : "no parameter set beat the prior on the training split; the prior is kept";
  sum.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return sum;
}

}  // namespace dteach::tuning
