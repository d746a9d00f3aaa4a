#pragma once
/// Each subcommand file defines one register_* function that adds its CLI11 subcommand.
/// A callback reports failures by throwing dteach::Error (printed by main as one line, exit 2)
/// or by calling exit_with(code) for a deliberate non-zero exit (e.g. a failed score threshold).
#include <CLI/CLI.hpp>

namespace dteach::cli {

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
