// dteach tune (options and defaults: `dteach tune --help`).
//
// Fits the recognizer thresholds to labelled logs (libs/tuning, docs/tuning.md) and writes a
// calibration that `dteach score --params` reads.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_prior.hpp"
#include "dteach/tuning/tune_search.hpp"
#include "dteach/tuning/tune_states.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

/// The library's defaults, read once (a TuneOptions temporary per field trips GCC 12's
/// -Wmaybe-uninitialized on its vectors).
const tuning::TuneOptions& defaults() {
  static const tuning::TuneOptions d;
  return d;
}

struct TuneArgs {
  std::vector<std::string> inputs;
  std::string prior;
  std::string output;
  std::string fix;
  double val = defaults().val_fraction;
  std::uint64_t seed = 0;
  std::string json;
  double fa_weight = defaults().fa_weight;
  int starts = defaults().starts;
  bool compare_search = false;
  std::string search_kind = "grid";
  LogInputArgs input;
  std::string zero_offset = "none";
  int search_levels = tuning::SearchOptions{}.levels;
  int search_samples = tuning::SearchOptions{}.samples;
  std::vector<const CLI::Option*> search_opts;  ///< --search, --search-levels, --search-samples
  bool force = false;
  bool progress = false;
  std::string threads = "auto";
  std::string margin = defaults().margin ? "on" : "off";
  bool per_state = false;  ///< --per-state
  std::string c2_mode;       ///< empty: the prior's
  double tau_r = 0.0;        ///< [s]; 0: from the transmission
  std::string transmission;  ///< calibration with K, D, B; empty: the embedded Panda's
  std::string tune_window = defaults().tune_window ? "on" : "off";  ///< dip and s too
  std::string dip_range = format_range(defaults().dip_range);  ///< "LO,HI"
  std::string s_range = format_range(defaults().s_range);      ///< "LO,HI" [s]
};

/// "LO,HI" of --dip-range / --s-range (ConfigError naming the option; the bounds themselves are
/// checked by TuneOptions::validate()).
tuning::Interval window_range(const std::string& option, const std::string& text) {
  const auto [lo, hi] = parse_lo_hi("tune", option, text, "0.3,1");
  return {lo, hi};
}

/// c2_mode decay's tau_r [s] of the transmission's joints (tuning::transmission_tau_r()).
double transmission_tau_r(const std::string& file) {
  const model::Calibration cal =
      file.empty() ? model::RobotModel::panda().calibration() : model::load_calibration(file);
  std::vector<tuning::Transmission> joints;
  for (const model::JointCalibration& j : cal.joints) {
    joints.push_back({j.name, j.stiffness, j.damping, j.motor_inertia});
  }
  try {
    return tuning::transmission_tau_r(
        joints, file.empty() ? std::string("the embedded Panda") : "'" + file + "'");
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("tune --c2-mode decay: ") + e.what() + " (give --tau-r)");
  }
}

/// The command as a canonical line (every option spelled out): deterministic provenance.
std::string command_line(const TuneArgs& a) {
  std::string c = "dteach tune";
  for (const auto& p : a.inputs) c += " " + p;
  if (!a.prior.empty()) c += " --prior " + a.prior;
  c += " -o " + a.output;
  if (!a.fix.empty()) c += " --fix " + a.fix;
  c += " --val " + format_shortest(a.val) + " --seed " + std::to_string(a.seed) + " --fa-weight " +
       format_shortest(a.fa_weight) + " --starts " + std::to_string(a.starts);
  if (a.zero_offset != "none") c += " --zero-offset " + a.zero_offset;
  // Spelled out only when it differs from the default, so that older commands read the same.
  if (a.margin != (defaults().margin ? "on" : "off")) c += " --margin " + a.margin;
  if (a.per_state) c += " --per-state";
  if (!a.c2_mode.empty()) c += " --c2-mode " + a.c2_mode;
  if (a.tau_r > 0.0) c += " --tau-r " + format_shortest(a.tau_r);
  if (!a.transmission.empty()) c += " --transmission " + a.transmission;
  if (a.tune_window != (defaults().tune_window ? "on" : "off")) c += " --tune-window " + a.tune_window;
  if (a.dip_range != format_range(defaults().dip_range)) c += " --dip-range " + a.dip_range;
  if (a.s_range != format_range(defaults().s_range)) c += " --s-range " + a.s_range;
  return c;
}

void run_tune(const TuneArgs& args) {
  const std::vector<std::filesystem::path> paths(args.inputs.begin(), args.inputs.end());
  tuning::TuneOptions options;
  // --per-state: each state's prior from the prior's per-state sections (none: the base map).
  recognizer::ParamSets priors;
  if (!args.compare_search) {
    // They shape the baseline search only: without it they did nothing, unremarked.
    for (const CLI::Option* o : args.search_opts) {
      if (o->count() > 0) {
        throw ConfigError("tune: --" + o->get_lnames().front() +
                          " sets the baseline search of --compare-search; give --compare-search "
                          "too, or leave it out");
      }
    }
  }
  if (args.per_state) {
    if (args.compare_search)
      throw ConfigError("tune: --compare-search cannot be combined with --per-state");
    if (!args.prior.empty()) priors = recognizer::load_param_sets(args.prior);
    options.prior = priors.locked;
  } else if (!args.prior.empty()) {
    options.prior = recognizer::load_params(args.prior);
  }
  // --c2-mode and tau_r apply to every prior tuned (both sets with --per-state).
  std::vector<recognizer::Params*> tuned_priors{&options.prior};
  if (args.per_state) tuned_priors.push_back(&priors.force_free);
  tuning::set_second_thresholds(
      tuned_priors,
      {args.c2_mode, args.tau_r > 0.0 ? std::optional<double>(args.tau_r) : std::nullopt,
       !args.transmission.empty()},
      {"--tau-r", "--transmission", "--c2-mode decay"},
      [&] { return transmission_tau_r(args.transmission); });
  if (args.per_state) priors.locked = options.prior;
  if (!args.fix.empty()) options.fixed = tuning::parse_fixed(args.fix);
  options.val_fraction = args.val;
  options.seed = args.seed;
  options.fa_weight = args.fa_weight;
  options.starts = args.starts;
  options.threads = thread_count(args.threads);
  if (args.margin != "on" && args.margin != "off") {
    throw ConfigError("tune --margin: '" + args.margin + "': expected on or off");
  }
  options.margin = args.margin == "on";
  if (args.tune_window != "on" && args.tune_window != "off") {
    throw ConfigError("tune --tune-window: '" + display_value(args.tune_window) +
                      "': expected on or off");
  }
  options.tune_window = args.tune_window == "on";
  options.dip_range = window_range("--dip-range", args.dip_range);
  options.s_range = window_range("--s-range", args.s_range);
  if (!options.tune_window && (options.dip_range != defaults().dip_range ||
                               options.s_range != defaults().s_range)) {
    throw ConfigError("tune --dip-range / --s-range: only with --tune-window on (dip and s are "
                      "held with off)");
  }
  options.validate();
  tuning::SearchOptions so;
  if (args.search_kind == "grid") {
    so.kind = tuning::SearchKind::grid;
  } else if (args.search_kind == "random") {
    so.kind = tuning::SearchKind::random;
  } else {
    throw ConfigError("tune --search: '" + args.search_kind + "': expected grid or random");
  }
  so.levels = args.search_levels;
  so.samples = args.search_samples;
  so.seed = args.seed;
  so.validate();
  OutputPlan plan(args.force);
  plan.logs(paths).input(args.prior).input(args.transmission);
  plan.output(args.output, "-o").output(args.json, "--json");

  for (const auto& f : args.input.files()) plan.input(f);
  const log::ReadOptions read{.allow_nan = false,
                              .columns = column_map(args.input, args.prior),
                              .bag = bag_options(args.input)};
  check_logs(log::list_logs(paths), read, args.input);
  const recognizer::OffsetParams offset = zero_offset(args.zero_offset);
  tuning::TuneData data = tuning::load_data(paths, read);
  // The thresholds are fitted to what the recognizer will see: tau_ext corrected once, the
  // remover gated by the prior's recognizer (docs/recognizer.md, "Beyond the paper").
  for (auto& e : data.logs) scoring::remove_offsets(e.log, options.prior, offset);
  for (const auto& e : data.logs) {
    if (!e.log.labels.empty()) continue;
    write_stream(stderr, "dteach: warning: log '" + e.log.meta.name +
                             "' has no labels (none in its file and no '" +
                             log::labels_sidecar_path(e.file).string() +
                             "' beside it): tuning takes every detection in it for a false one\n");
  }
  if (args.per_state) {
    const tuning::StatesSummary states =
        tuning::TuneStates(options, priors, data, progress_bar(args.progress, "solves"));
    plan.stage_text(args.output,
                    tuning::calibration_yaml(states, data, {command_line(args), args.prior}));
    if (!args.json.empty()) {
      plan.stage_text(args.json, "{\"locked\": " + tuning::report_json(states.locked, nullptr) +
                                     ", \"force_free\": " +
                                     tuning::report_json(states.force_free, nullptr) + "}\n");
    }
    plan.commit(states.full_report() + zero_offset_line(offset) + "tune: wrote " + args.output +
                "\n");
    return;
  }
  const tuning::TuneSummary summary =
      tuning::Tune(options, data, progress_bar(args.progress, "solves"));
  std::string text = summary.full_report() + zero_offset_line(offset);

  std::unique_ptr<tuning::SearchResult> search;
  if (args.compare_search) {
    search = std::make_unique<tuning::SearchResult>(
        tuning::compare_search(options, so, data, summary));
    text += search->brief_report() + "\n";
  }
  plan.stage_text(args.output,
                  tuning::calibration_yaml(summary, data, {command_line(args), args.prior}));
  text += "tune: wrote " + args.output + "\n";
  if (!args.json.empty()) plan.stage_text(args.json, tuning::report_json(summary, search.get()));
  // With the JSON report on stdout the text goes to stderr.
  plan.commit(text);
}

}  // namespace

void register_tune(CLI::App& app) {
  auto args = std::make_shared<TuneArgs>();
  CLI::App* sub = app.add_subcommand(
      "tune", "Fit the recognizer thresholds (c1, a, t1, t2, e_v, e_f; dip, s with --tune-window) to labelled logs with Ceres "
              "and write a calibration; exact before/after figures on a split by log");
  sub->add_option("PATH", args->inputs,
                  "Labelled logs (" + std::string(kLogFormats) + ") or directories")
      ->required()
      ->type_name("");
  sub->add_option("--prior", args->prior,
                  "Prior calibration: start, regularisation target and 'before' (default: the "
                  "paper's Table 2)")
      ->transform(shipped_file("--prior"))
      ->check(input_file())
      ->type_name("FILE");
  add_output_option(*sub, args->output, "Tuned calibration YAML to write");
  sub->add_option("--fix", args->fix,
                  "Hold parameters, e.g. t1,t2 or t1=0.1,t2=0.3 (also a_min, dip, s)")
      ->type_name("LIST");
  sub->add_option("--val", args->val, "Fraction of the logs held out for validation")
      ->type_name("X")
      ->capture_default_str();
  add_seed_option(*sub, args->seed, "Seed of the split and the starts")->capture_default_str();
  add_json_option(*sub, args->json, "Also write the report as JSON to FILE ('-' = stdout)");
  sub->add_option("--fa-weight", args->fa_weight,
                  "Cost of a false activation while locked relative to a miss")
      ->type_name("X")
      ->capture_default_str();
  sub->add_option("--starts", args->starts, "Optimisation starts (the prior, then random)")
      ->transform(whole_number<int>())
      ->type_name("N")
      ->capture_default_str();
  sub->add_flag("--compare-search", args->compare_search,
                "Also run a grid/random search on the same split and report its F1 and evaluations");
  args->search_opts.push_back(
      sub->add_option("--search", args->search_kind, "Baseline kind of --compare-search")
          ->type_name("grid|random")
          ->capture_default_str());
  args->search_opts.push_back(
      sub->add_option("--search-levels", args->search_levels, "Grid values per free group")
          ->transform(whole_number<int>())
          ->type_name("N")
          ->capture_default_str());
  args->search_opts.push_back(
      sub->add_option("--search-samples", args->search_samples, "Random search draws")
          ->transform(whole_number<int>())
          ->type_name("N")
          ->capture_default_str());
  sub->add_flag("--force", args->force,
                "Overwrite an existing output calibration or --json report");
  add_threads_option(*sub, args->threads,
                     "Threads of the surrogate solves (auto: all hardware threads); the output does "
                     "not depend on it");
  sub->add_option("--margin", args->margin,
                  "Safe margin: move each threshold into the interval where the exact training "
                  "result holds, away from the edge where false activations appear")
      ->type_name("on|off")
      ->capture_default_str();
  add_progress_flag(*sub, args->progress);
  add_log_input_options(*sub, args->input);
  add_zero_offset_option(*sub, args->zero_offset);
  sub->add_flag("--per-state", args->per_state,
                "Tune the locked and the force-free recognizer sets, each on the logs' samples in "
                "its state, and write both (recognizer.force_free:, docs/tuning.md)");
  sub->add_option("--c2-mode", args->c2_mode,
                  "Second-threshold rule: constant (c2 = a p1, the paper's) or decay (beyond the "
                  "paper: a_min tuned too, tau_r held; docs/recognizer.md) (default: the prior's)")
      ->check(CLI::IsMember({"constant", "decay"}))
      ->type_name("constant|decay");
  sub->add_option("--tau-r", args->tau_r,
                  "c2_mode decay: ringing time constant (default: from --transmission, 2 B / D "
                  "of its slowest joint; not with --transmission)")
      ->check(positive_number())
      ->type_name("S");
  sub->add_option("--transmission", args->transmission,
                  "c2_mode decay: calibration whose model: joints give K, D, B for tau_r (default: "
                  "the embedded Panda, calibration/panda.yaml; not with --tau-r)")
      ->transform(shipped_file("--transmission"))
      ->check(input_file())
      ->type_name("FILE");
  sub->add_option("--tune-window", args->tune_window,
                  "Also tune the recognizer's dip and s, by an exact grid search after the solves "
                  "(docs/tuning.md, \"dip and s\")")
      ->type_name("on|off")
      ->capture_default_str();
  sub->add_option("--dip-range", args->dip_range,
                  "With --tune-window on: bounds of dip, at most 1")
      ->type_name("LO,HI")
      ->capture_default_str();
  sub->add_option("--s-range", args->s_range, "With --tune-window on: bounds of s [s]")
      ->type_name("LO,HI")
      ->capture_default_str();
  sub->callback([args] { run_tune(*args); });
}

}  // namespace dteach::cli
