// dteach synth signals / dteach synth scenario (options and defaults: `dteach synth signals
// --help`, `dteach synth scenario --help`).
//
// `synth` groups the generators: `signals` is the seeded signal-level one, `scenario` runs a
// scripted closed-loop physical simulation (both libs/sim; docs/simulator.md).
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/log/io.hpp"
#include "dteach/sim/scenario.hpp"
#include "dteach/sim/signals.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"
#include "synth_realism.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct SignalsArgs {
  std::uint64_t seed = 0;
  int logs = 1;
  double duration_s = 0.0;
  double rate_hz = 0.0;
  double jitter = 0.0;
  std::string config;
  std::string output;
  bool force = false;
  std::string compression;  ///< --compression
  bool full_report = false;
  // Which optional flags were given, so they override the config file only when present.
  CLI::Option* logs_opt = nullptr;
  CLI::Option* duration_opt = nullptr;
  CLI::Option* rate_opt = nullptr;
  CLI::Option* jitter_opt = nullptr;
  // The generalization options (datasets/signals-generalization.yaml, issue #20), "LO,HI".
  RangeOption second_ratio, resonance_hz, damping_ratio, fast_interval;
  double fast_double_taps = 0.0;
  CLI::Option* fast_opt = nullptr;
  bool resonance_per_log = false;
};

void run_signals(const SignalsArgs& args) {
  sim::SignalOptions o;
  if (!args.config.empty()) o = sim::load_options(args.config);
  o.seed = args.seed;
  if (args.logs_opt->count() > 0) o.logs = args.logs;
  if (args.duration_opt->count() > 0) o.duration_s = args.duration_s;
  if (args.rate_opt->count() > 0) o.rate_hz = args.rate_hz;
  if (args.jitter_opt->count() > 0) o.jitter = args.jitter;
  // Each range given overrides the config file's.
  args.second_ratio.apply("synth signals", "0.4,1.1", o.tap.second_ratio);
  args.resonance_hz.apply("synth signals", "30,45", o.tap.resonance_hz);
  args.damping_ratio.apply("synth signals", "0.05,0.1", o.tap.damping_ratio);
  args.fast_interval.apply("synth signals", "0.04,0.08", o.tap.fast_interval);
  if (args.fast_opt->count() > 0) o.events.fast_double_tap = {args.fast_double_taps, -1};
  if (args.resonance_per_log) o.tap.resonance_per_log = true;
  o.validate();

  // Decide and check the output before generating, so a typo costs nothing.
  const fs::path out(args.output);
  const LogTarget kind =
      log_target(out, {LogTarget::hdf5, LogTarget::csv, LogTarget::directory});
  OutputPlan plan(args.force);
  plan.hdf5(hdf5_write_options(args.compression));
  plan.input(args.config);
  if (kind == LogTarget::csv && o.logs != 1) {
    throw ConfigError("output '" + out.string() + "' is one CSV log but --logs is " +
                      std::to_string(o.logs) + "; give a directory (ending in '/') instead");
  }
  // A directory's file names come from the generated logs; they are checked once those exist.
  plan.log(out, kind);

  const sim::SignalSummary summary = sim::GenerateSignals(o);
  if (!summary.ok()) {
    throw Error("synth signals: " + std::string(sim::to_string(summary.status)) + ": " +
                summary.message);
  }

  // Every file is complete before any is renamed, and after the report reached stdout.
  if (kind == LogTarget::directory) {
    for (const auto& lg : summary.logs) plan.csv_log(out / (lg.meta.name + ".csv"));
    for (const auto& lg : summary.logs) {
      plan.stage_logs(out / (lg.meta.name + ".csv"), std::span(&lg, 1));
    }
  } else {
    plan.stage_logs(out, summary.logs);
  }
  plan.commit((args.full_report ? summary.full_report() : summary.brief_report()) + "wrote " +
              out.string() + "\n");
}

struct ScenarioArgs {
  std::string file;
  std::uint64_t seed = 0;
  ModelArgs model;
  std::string output;
  bool force = false;
  std::string compression;  ///< --compression
  bool full_report = false;
  std::string realism;  ///< --realism; empty: the scenario's `realism:` key
};

void run_scenario(const ScenarioArgs& args) {
  sim::Scenario sc = scenario_with_realism(args.file, args.realism);
  sc.seed = args.seed;
  const fs::path out(args.output);
  const LogTarget kind = log_target(out, {LogTarget::hdf5, LogTarget::csv});
  OutputPlan plan(args.force);
  plan.hdf5(hdf5_write_options(args.compression));
  plan.input(args.file).input(sim::controller_file(sc)).inputs(args.model.files());
  plan.inputs(realism_files(sc, args.realism));
  plan.log(out, kind);
  const std::optional<model::RobotModel> m = load_model(args.model);
  const sim::ScenarioSummary summary = sim::Simulate(sc, model_ptr(m));
  if (!summary.ok()) {
    throw Error("synth scenario " + args.file + ": " + std::string(sim::to_string(summary.status)) +
                ": " + summary.message);
  }
  plan.stage_logs(out, std::span(&summary.log, 1));
  plan.commit((args.full_report ? summary.full_report() : summary.brief_report()) + model_line(m) +
              realism_line(sc, args.realism) + "wrote " + out.string() + "\n");
}

}  // namespace

void register_synth(CLI::App& app) {
  CLI::App* synth = app.add_subcommand("synth", "Generate synthetic labelled joint logs");
  synth->require_subcommand(1);

  auto args = std::make_shared<SignalsArgs>();
  CLI::App* sig = synth->add_subcommand(
      "signals",
      "Seeded signal-level logs: double taps, single taps with resonance, pseudo double taps, "
      "pushes and teaching, in locked and force-free stretches, labelled (libs/sim)");
  add_seed_option(*sig, args->seed, "Random seed; the same seed and options give the same bytes")
      ->required();
  // The defaults shown are the generator's; the flags override a --config file only when given.
  const sim::SignalOptions d;
  args->logs_opt = sig->add_option("--logs", args->logs, "Number of logs")
                       ->transform(whole_number<int>())
                       ->type_name("N")
                       ->default_str(std::to_string(d.logs));
  args->duration_opt = sig->add_option("--duration", args->duration_s, "Length of each log [s]")
                           ->type_name("S")
                           ->default_str(format_shortest(d.duration_s));
  args->rate_opt = sig->add_option("--rate", args->rate_hz, "Nominal sample rate [Hz]")
                       ->type_name("HZ")
                       ->default_str(format_shortest(d.rate_hz));
  args->jitter_opt =
      sig->add_option("--jitter", args->jitter,
                      "Timestamp jitter, fraction of the sample period in [0, 0.9]")
          ->type_name("X")
          ->default_str(format_shortest(d.jitter));
  add_range_option(*sig, "--second-ratio", args->second_ratio, d.tap.second_ratio,
                   "Second tap peak / first tap peak of a double tap, drawn uniformly [-]");
  add_range_option(*sig, "--resonance-hz", args->resonance_hz, d.tap.resonance_hz,
                   "Natural frequency of the ringing after each tap [Hz]");
  add_range_option(*sig, "--damping-ratio", args->damping_ratio, d.tap.damping_ratio,
                   "Damping ratio of that mode [-]");
  add_range_option(*sig, "--fast-interval", args->fast_interval, d.tap.fast_interval,
                   "Peak-to-peak time of a fast double tap (a negative, under t1) [s]");
  args->fast_opt =
      sig->add_option(
             "--fast-double-taps", args->fast_double_taps,
             "Fast double taps (two taps closer than t1, labelled pseudo_double_tap) per minute")
          ->type_name("PER_MIN")
          ->default_str(format_shortest(d.events.fast_double_tap.per_minute));
  sig->add_flag("--resonance-per-log", args->resonance_per_log,
                "Draw the resonance frequency and damping once per log instead of per tap");
  sig->add_option("--config", args->config,
                  "YAML file of generator options (keys as in SignalOptions); flags override it")
      ->type_name("FILE");
  add_output_option(*sig, args->output,
                    "Output: OUT.h5 (all logs in one HDF5 file), OUT.csv (one log) or DIR/ (a CSV "
                    "per log)",
                    "FILE|DIR/");
  add_compression_option(*sig, args->compression);
  sig->add_flag("--force", args->force, "Overwrite existing output files");
  sig->add_flag("--full-report", args->full_report,
                "Print every generated event with its drawn parameters");
  sig->callback([args] { run_signals(*args); });

  auto sargs = std::make_shared<ScenarioArgs>();
  CLI::App* scn = synth->add_subcommand(
      "scenario",
      "Closed-loop physical simulation of a scripted scenario (flexible-joint Panda, cascade "
      "controller, momentum observer, interactions): one labelled log (libs/sim)");
  scn->add_option("SCENARIO", sargs->file, "Scenario YAML (docs/simulator.md, datasets/scenarios/)")
      ->required()
      ->transform(shipped_file("SCENARIO"))
      ->check(input_file())
      ->type_name("");
  add_seed_option(*scn, sargs->seed,
                  "Random seed (replaces the file's); the same seed gives the same bytes")
      ->required();
  add_output_option(*scn, sargs->output, "Output: OUT.h5 / OUT.hdf5, or OUT.csv");
  add_compression_option(*scn, sargs->compression);
  add_model_options(*scn, sargs->model);
  add_realism_option(*scn, sargs->realism, "the scenario's realism: key");
  scn->add_flag("--force", sargs->force, "Overwrite an existing output file");
  scn->add_flag("--full-report", sargs->full_report,
                "Print every timeline entry with its drawn parameters and ground truth");
  scn->callback([sargs] { run_scenario(*sargs); });
  register_synth_dataset(*synth);
  register_synth_excitation(*synth);
}

}  // namespace dteach::cli
