#pragma once
/// Per-state recognizer parameter sets (paper Section III.B: in force-free teaching the human's
/// guiding force makes recognition harder than on a locked arm, so the two states may need
/// different thresholds). In a calibration file they are the optional `locked:` and
/// `force_free:` maps inside `recognizer:` (docs/formats.md, "Recognizer parameters").
#include <filesystem>
#include <string>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {

/// The set used while the arm is locked (every state but force-free: closed, locked and all the
/// playback states) and the one used in force-free teaching.
struct ParamSets {
  Params locked;
  Params force_free;

  /// The two sets differ: the state machines and the scorer then run one recognizer per set.
  [[nodiscard]] bool per_state() const noexcept { return !(locked == force_free); }
  /// validate() of both plus equal c1 sizes (one robot); ConfigError naming the set.
  void validate() const;
  friend bool operator==(const ParamSets&, const ParamSets&) = default;
};

/// Both sets equal to `p` (a file without sections; a plain Params).
[[nodiscard]] inline ParamSets same_sets(const Params& p) { return {p, p}; }

/// Reads `recognizer:` (as load_params) and its optional sections: each of `locked:` and
/// `force_free:` is a partial override, its keys replacing the base map's for that state (a full
/// map is a full set); a state without a section uses the base. Unknown keys, bad values, a
/// section that is not a map and an invalid merged set are located one-line InputErrors.
[[nodiscard]] ParamSets load_param_sets(const std::filesystem::path& file);
/// Same from YAML text (`origin` names it in messages).
[[nodiscard]] ParamSets parse_param_sets(const std::string& yaml_text, const std::string& origin);
/// YAML text of a calibration holding `sets`: the locked set as the base map (what readers without
/// per-state sets use), then, when the sets differ, the force-free set in full as
/// `recognizer.force_free:`; round-trips bit-exactly through parse_param_sets. Without per-state
/// sets it is exactly to_yaml(sets.locked, comment).
[[nodiscard]] std::string to_yaml(const ParamSets& sets, const std::string& comment = "");

}  // namespace dteach::recognizer
