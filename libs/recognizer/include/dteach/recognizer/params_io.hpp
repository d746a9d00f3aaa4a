#pragma once
/// Recognizer parameters in YAML calibration files (calibration/*.yaml).
#include <filesystem>
#include <string>
#include <vector>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer {

/// Reads the `recognizer:` map of a calibration YAML file (keys as in Params; e_v in degrees).
/// Missing keys keep the Table 2 defaults; unknown keys are errors. Validated. Other top-level
/// sections are ignored: e.g. the `tuning:` provenance (data hashes, metrics, command) that
/// `dteach tune` writes after the `recognizer:` map (docs/tuning.md).
/// InputError naming the file and key on failure.
[[nodiscard]] Params load_params(const std::filesystem::path& file);
/// Same from YAML text (`origin` names it in messages).
[[nodiscard]] Params parse_params(const std::string& yaml_text, const std::string& origin);
/// YAML text of a calibration file holding `params` (round-trips bit-exactly through load).
[[nodiscard]] std::string to_yaml(const Params& params, const std::string& comment = "");
/// The JSON object the reports (`dteach recognize`, `score`, `tune`) write for `params`, as text:
/// c1, a, t1, t2, s, e_v (degrees), e_f, dip, and in c2_mode decay also c2_mode, a_min and
/// tau_r (beyond the paper: only when used). Numbers round-trip exactly.
[[nodiscard]] std::string to_json(const Params& params);
/// Valid settings that are probably mistakes, one line each with the reason (the CLI prints them
/// as warnings): a >= 1 (the second peak must reach the first: only a harder second tap counts);
/// in c2_mode decay, a_min >= 1 instead.
[[nodiscard]] std::vector<std::string> advisories(const Params& params);

}  // namespace dteach::recognizer
