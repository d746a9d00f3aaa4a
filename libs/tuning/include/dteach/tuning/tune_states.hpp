#pragma once
/// `dteach tune --per-state`: the locked and the force-free recognizer sets (paper Section
/// III.B; recognizer/param_sets.hpp) tuned together, each by Tune() on the pieces of the logs
/// recorded in its state (docs/formats.md, "Recognizer parameters", per-state tuning).
#include <string>

#include "dteach/core/progress.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/tuning/tune.hpp"

namespace dteach::tuning {

/// Which pieces state_data() cuts.
enum class TuneState : std::uint8_t {
  locked,      ///< every state but force_free (and the whole of a log without a state channel)
  force_free,  ///< force-free teaching
};
[[nodiscard]] std::string_view to_string(TuneState s) noexcept;

/// The logs of `data` cut into the runs of samples in `state`, one entry per run, named
/// "<log>@<state><n>" (n from 1 in time order). A run starts once every |tau_ext_i| has stayed
/// below prior.c1_i / c1_factor (the smallest threshold the search can reach) for prior.s, so the
/// ringing of the double tap that entered the state cannot start a candidate at the piece's first
/// sample; it ends one sample after the state's last, the sample at which a double tap that left
/// the state is decided. A piece keeps the labels whose t_start lies between its first sample
/// and the state's last. Logs without a state channel are wholly locked. Runs shorter than two
/// samples are dropped.
[[nodiscard]] TuneData state_data(const TuneData& data, TuneState state,
                                  const recognizer::Params& prior, double c1_factor);

/// The two Tune() results.
struct StatesSummary {
  TuneSummary locked;
  TuneSummary force_free;
  [[nodiscard]] recognizer::ParamSets tuned() const { return {locked.tuned, force_free.tuned}; }
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Tunes each set on state_data() of its state, with `options` and the state's prior
/// (options.prior is replaced by priors.locked / priors.force_free). InputError naming the state
/// when a state's pieces cannot be tuned (fewer than two, no double-tap label in training, ...).
/// `progress` counts the solves of both sets as one job: the force_free set's continue the
/// locked set's, whose total includes the force_free set's plan.
[[nodiscard]] StatesSummary TuneStates(  // NOLINT(readability-identifier-naming)
    const TuneOptions& options, const recognizer::ParamSets& priors, const TuneData& data,
    const Progress& progress = {});

/// Calibration YAML of both sets (recognizer::to_yaml(ParamSets)): the locked set's `tuning:`
/// provenance, then the force-free one's as `tuning_force_free:` (both ignored by the loaders).
/// `data` is what TuneStates() was given: its input files (the pieces keep them) are each
/// section's `data:`, so the logs need not be cut again here. Deterministic as
/// calibration_yaml().
[[nodiscard]] std::string calibration_yaml(const StatesSummary& summary, const TuneData& data,
                                           const Provenance& provenance);

}  // namespace dteach::tuning
