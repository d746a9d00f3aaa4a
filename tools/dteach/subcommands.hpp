#pragma once
/// Each subcommand file defines one register_* function that adds its CLI11 subcommand.
/// A callback reports failures by throwing dteach::Error (printed by main as one line, exit 2)
/// or by calling exit_with(code) for a deliberate non-zero exit (e.g. a failed score threshold).
#include <CLI/CLI.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/recognizer/recognizer.hpp"

namespace dteach::cli {

/// Writes `text` to standard output and flushes; IoError when that fails (a closed pipe, a
/// full disk), so a report is never silently lost.
void write_stdout(std::string_view text);

/// Recognizer parameters from `--params FILE` (when not empty, else `base`) with the `--set
/// key=value` overrides applied in order; not validated (the library validates for the dof).
[[nodiscard]] recognizer::Params recognizer_params(const std::string& params_file,
                                                   const std::vector<std::string>& sets,
                                                   recognizer::Params base = {});

/// Thrown by a subcommand to exit with `code` after printing nothing more.
struct Exit {
  int code;
};

void register_inspect(CLI::App& app);
void register_convert(CLI::App& app);
void register_recognize(CLI::App& app);
void register_score(CLI::App& app);
void register_synth(CLI::App& app);
void register_estimate(CLI::App& app);
void register_teach(CLI::App& app);
void register_replay(CLI::App& app);
void register_tune(CLI::App& app);
void register_identify(CLI::App& app);
/// `dteach synth dataset` and `dteach synth excitation`, added under the `synth` subcommand.
void register_synth_dataset(CLI::App& synth);
void register_synth_excitation(CLI::App& synth);

}  // namespace dteach::cli
