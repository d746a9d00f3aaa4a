#pragma once
// The one reader of a map of recognizer parameters, shared by the base `recognizer:` map
// (params_io.cpp) and its per-state sections (param_sets.cpp), so both accept the same keys and
// values with the same messages.
#include <yaml-cpp/yaml.h>

#include <array>
#include <string>
#include <string_view>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::recognizer::detail {

/// Keys of the per-state sections inside `recognizer:` (param_sets.hpp).
inline constexpr std::array<std::string_view, 2> kStateSections{"locked", "force_free"};

/// Overrides in `p` every parameter given in the map `node` (named `path` in messages); the
/// per-state section keys are skipped (param_sets.cpp reads them). Checks neither unknown keys
/// nor the resulting set (callers do, with their own key lists and context).
void apply_params(const YAML::Node& node, const std::string& origin, const std::string& path,
                  Params& p);

/// True when `p`'s decay keys are not all at their defaults (to_yaml then writes them).
[[nodiscard]] bool uses_decay_keys(const Params& p);

/// to_yaml(p, comment), with the decay keys (c2_mode, a_min, tau_r) written even at their
/// defaults when `decay_keys`: a per-state section must state them whenever the base map it
/// overrides does not have the defaults, or the section inherits the base map's.
[[nodiscard]] std::string params_yaml(const Params& p, const std::string& comment, bool decay_keys);

}  // namespace dteach::recognizer::detail
