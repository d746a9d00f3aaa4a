#pragma once
// `--realism none|panda|FILE` on every command that runs a simulated plant (synth dataset,
// synth scenario, teach, closed-loop replay): the option, the lookup of a profile file and its
// override of a scenario's `realism:` key (docs/simulator.md, "Realistic simulation").
#include <filesystem>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "dteach/sim/realism.hpp"
#include "dteach/sim/scenario.hpp"

namespace dteach::cli {

/// Adds `--realism` to `cmd` into `value`. `absent` (non-empty) says in the description what no
/// option means (the scenario's key); empty: `value`'s initial value is the default shown. A relative FILE not in the working directory
/// is looked up in the shipped data directory (as --calibration is), with a note on stderr.
CLI::Option* add_realism_option(CLI::App& cmd, std::string& value, const std::string& absent);
/// The profile `value` names: `none`, `panda` (names first), else a realism YAML file. A missing
/// file is a one-line ConfigError naming it and the lookup.
[[nodiscard]] sim::RealismProfile realism_profile(const std::string& value);
/// The files `value` reads (none for the built-in names), for the output rule.
[[nodiscard]] std::vector<std::filesystem::path> realism_files(const std::string& value);
/// The realism files a run of scenario `sc` reads: the given --realism's (non-empty `value`),
/// else the profile file its `realism:` key named.
[[nodiscard]] std::vector<std::filesystem::path> realism_files(const sim::Scenario& sc,
                                                               const std::string& value);
/// The scenario `file`, a given --realism (non-empty `value`) replacing its `realism:` key: the
/// key's file is then not looked up (the option wins even when it is missing); "" keeps the key.
[[nodiscard]] sim::Scenario scenario_with_realism(const std::filesystem::path& file,
                                                  const std::string& value);
/// One output line naming a given --realism ("realism: <name> (--realism)\n"), "" when absent.
[[nodiscard]] std::string realism_line(const sim::Scenario& sc, const std::string& value);

}  // namespace dteach::cli
