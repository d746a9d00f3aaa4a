// Grid and random search baselines over the tuner's box (docs/tuning.md, "Baseline").
#include "dteach/tuning/tune_search.hpp"

#include <chrono>
#include <cmath>
#include <limits>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/random.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::tuning {

namespace {
const Validator kSearchCheck("search option");
}  // namespace

void SearchOptions::validate() const {
  if (levels < 2) kSearchCheck.fail("levels", std::to_string(levels), "must be >= 2");
  if (samples < 1) kSearchCheck.fail("samples", std::to_string(samples), "must be >= 1");
}

std::string SearchResult::brief_report() const {
  auto f = [](double v) { return scoring::format_number(v); };
  return std::string("search (") + (kind == SearchKind::grid ? "grid" : "random") + "): " +
         std::to_string(evaluations) + " exact evaluations, best training F1 " +
         f(train.total.f1()) + ", validation F1 " + f(val.total.f1()) + " (" +
         f(val.total.fp_per_hour()) + " FP/h); incumbent reached the training target after " +
         (evaluations_to_train_target < 0 ? std::string("never")
                                          : std::to_string(evaluations_to_train_target)) +
         ", the validation target after " +
         (evaluations_to_val_target < 0 ? std::string("never")
                                        : std::to_string(evaluations_to_val_target)) +
         " evaluations";
}

SearchResult search(const TuneOptions& options, const SearchOptions& so, const TuneData& data,
                    const Split& split) {
  const auto wall0 = std::chrono::steady_clock::now();
  so.validate();
  if (data.logs.empty()) throw InputError("search: no logs given");
  const Space space = make_space(options, data.logs.front().log.dof());
  recognizer::Params base = options.prior;
  // Fixed values exactly as the tuner holds them.
  for (const FixedParam& f : options.fixed) {
    if (!f.value) continue;
    if (f.name == "a") base.a = *f.value;
    if (f.name == "t1") base.t1 = *f.value;
    if (f.name == "t2") base.t2 = *f.value;
    if (f.name == "e_v") base.e_v = *f.value;
    if (f.name == "e_f") base.e_f = *f.value;
  }
  const int dof = space.dof;
  const auto n = static_cast<std::size_t>(space.size());

  SearchResult res;
  res.kind = so.kind;
  bool have = false;
  auto consider = [&](const std::vector<double>& x) {
    const recognizer::Params p = space.to_params(x, base);
    if (!(p.t1 < p.t2)) return;  // cannot happen inside the box; kept as a guard
    const Metrics m = evaluate(data, split.train, p, options);
    ++res.evaluations;
    if (!have || better(m, res.train)) {
      have = true;
      res.best = p;
      res.train = m;
      res.val = evaluate(data, split.val, p, options);
      ++res.val_evaluations;
    }
    if (res.evaluations_to_train_target < 0 && res.train.total.f1() >= so.target_train_f1) {
      res.evaluations_to_train_target = res.evaluations;
    }
    if (res.evaluations_to_val_target < 0 && res.val.total.f1() >= so.target_val_f1) {
      res.evaluations_to_val_target = res.evaluations;
    }
  };

  if (so.kind == SearchKind::grid) {
    // Groups: c1 as one scale of the prior's shape, then each free scalar.
    std::vector<int> groups;  // -1 = c1 scale, else coordinate index
    if (!space.fixed[0]) groups.push_back(-1);
    for (int i = dof; i < space.size(); ++i) {
      if (!space.fixed[static_cast<std::size_t>(i)]) groups.push_back(i);
    }
    const double total = std::pow(static_cast<double>(so.levels), static_cast<double>(groups.size()));
    if (total > 5e6) {
      kSearchCheck.fail("levels", std::to_string(so.levels),
                  "must give at most 5e6 evaluations (over " + std::to_string(groups.size()) +
                      " free groups it gives " + format_shortest(total) + ")");
    }
    std::vector<int> idx(groups.size(), 0);
    const double lf = 1.0 / (so.levels - 1);
    while (true) {
      std::vector<double> x = space.origin;
      for (std::size_t g = 0; g < groups.size(); ++g) {
        const double u = idx[g] * lf;
        if (groups[g] < 0) {
          // c1 = prior c1 * scale, scale log-spaced in [1 / c1_factor, c1_factor].
          const double ls = std::log(options.c1_factor) * (2.0 * u - 1.0);
          for (int i = 0; i < dof; ++i) x[static_cast<std::size_t>(i)] = space.origin[static_cast<std::size_t>(i)] + ls;
        } else {
          const auto c = static_cast<std::size_t>(groups[g]);
          x[c] = space.lower[c] + u * (space.upper[c] - space.lower[c]);
        }
      }
      consider(x);
      std::size_t g = 0;
      for (; g < groups.size(); ++g) {
        if (++idx[g] < so.levels) break;
        idx[g] = 0;
      }
      if (g == groups.size()) break;
    }
  } else {
    Rng rng = Rng::stream(so.seed, 0x5345, 3);
    for (int k = 0; k < so.samples; ++k) {
      std::vector<double> x = space.origin;
      for (std::size_t i = 0; i < n; ++i) {
        const double u = rng.uniform();
        if (!space.fixed[i]) x[i] = space.lower[i] + u * (space.upper[i] - space.lower[i]);
      }
      consider(x);
    }
  }
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

SearchResult compare_search(const TuneOptions& options, SearchOptions so, const TuneData& data,
                            const TuneSummary& tuned) {
  so.target_train_f1 = tuned.tuned_train.total.f1();
  so.target_val_f1 = tuned.tuned_val.total.f1();
  const Split split = make_split(data.logs.size(), options.val_fraction, options.seed);
  return search(options, so, data, split);
}

}  // namespace dteach::tuning
