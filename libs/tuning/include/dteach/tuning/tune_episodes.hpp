#pragma once
/// Candidate episodes for recognizer tuning: every place in a labelled log where Algorithm 1
/// could start a candidate under relaxed thresholds, reduced once to the numbers its decisions
/// depend on (first peaks, precondition integrals, the spikes after the first peak). The smooth
/// surrogate of docs/tuning.md is a function of these numbers and the thresholds only.
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "dteach/log/log.hpp"

namespace dteach::tuning {

/// How episodes are found (validated).
struct EpisodeOptions {
  /// relaxed first-peak threshold per joint [Nm]: an episode starts when any |f_i| exceeds it;
  /// the tuner never lets c1 go below it (the surrogate knows nothing under it)
  std::vector<double> c1_floor = {2, 2, 1, 1, 0.5, 0.5, 0.25};
  /// spikes are recorded up to this long after each joint's first peak [s]; >= the largest t2
  double horizon_s = 1.0;
  /// the recognizer's precondition window s [s] (held fixed by the tuner)
  double s = 0.1;
  /// how late after a double_tap label's end a detection still matches it [s] (scoring's tol)
  double tol = 0.15;

  /// ConfigError naming the field, its value and the violated constraint.
  void validate() const;
};

/// A local maximum of |f_i| after the first peak.
struct Spike {
  double t_v = 0.0;     ///< time after the joint's first peak [s]
  double peak = 0.0;    ///< |f_i| at the maximum [Nm]
  double valley = 0.0;  ///< smallest |f_i| since the previous maximum (or the first peak) [Nm]
};

/// One candidate: the first excursion over c1_floor and what follows it within horizon_s. The
/// next episode may start inside that horizon (after the excursion and the hold-off, R8), so
/// consecutive episodes can share spikes.
struct Episode {
  std::size_t log = 0;   ///< index of the log in the span given to extract_episodes
  double t_start = 0.0;  ///< first sample over c1_floor [s]
  double t_p1 = 0.0;     ///< time of the leading joint's first peak [s]
  double int_v = 0.0;    ///< integral of ||dq|| over the s-window before t_start [deg]
  double int_f = 0.0;    ///< integral of ||tau_ext|| over the s-window before t_start [Nm s]
  std::vector<double> p1;                  ///< first peak |f_i| per joint [Nm]
  std::vector<std::vector<Spike>> spikes;  ///< per joint, in time order
  /// a double tap to accept: the first episode whose t_p1 lies inside a double_tap label
  bool positive = false;
  /// behaviour state at t_p1 is locked: a detection here would be an unintended unlock
  bool locked = false;
  /// kind of the label holding t_p1 ("background" when none): for reports
  std::string kind;
};

/// Every episode of a set of logs.
struct EpisodeSet {
  std::vector<Episode> episodes;
  long long double_taps = 0;   ///< double_tap labels in the logs
  long long unreachable = 0;   ///< double_tap labels without an episode (misses at any threshold)
  [[nodiscard]] long long positives() const noexcept { return double_taps - unreachable; }
  [[nodiscard]] long long negatives() const noexcept {
    return static_cast<long long>(episodes.size()) - positives();
  }
};

/// Extracts the episodes of `logs` (each needs dq and tau_ext). Validates `options` against the
/// logs' dof (ConfigError) and the logs' channels (InputError naming the log).
[[nodiscard]] EpisodeSet extract_episodes(std::span<const log::JointLog> logs,
                                          const EpisodeOptions& options);

}  // namespace dteach::tuning
