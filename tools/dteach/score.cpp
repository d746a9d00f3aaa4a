// dteach score (options and defaults: `dteach score --help`).
//
// Runs the recognizer over every log and scores its detections against the double_tap labels
// (rules in dteach/scoring/scoring.hpp). Exit 1 when a threshold fails, 2 on errors.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/recognizer.hpp"
#include "dteach/scoring/scoring.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

struct ScoreArgs {
  std::vector<std::string> inputs;
  std::string params_file;
  std::vector<std::string> sets;
  double tol = scoring::ScoreOptions{}.tol;
  std::string json;  ///< empty: none; "-": stdout (the report then goes to stderr); else a file
  std::optional<double> min_f1;
  std::optional<double> max_fp_per_hour;
  bool allow_nan = false;
  LogInputArgs input;
  std::string zero_offset = "none";
  bool force = false;
  bool keep_going = false;
  bool progress = false;
  std::string threads = "auto";
};

/// The option spelling of a threshold key ("min_f1" -> "--min-f1"), for messages users can act on.
std::string flag_of(std::string key) {
  for (char& c : key) {
    if (c == '_') c = '-';
  }
  return "--" + key;
}

void run_score(const ScoreArgs& args) {
  const std::vector<std::filesystem::path> paths(args.inputs.begin(), args.inputs.end());
  // Everything that can be refused is checked before the (possibly long) pass over the logs.
  // Per-state sets (recognizer.locked / force_free): the locked set is the scored params, the
  // force-free set scores the candidates that began in force_free.
  const recognizer::ParamSets sets = recognizer_param_sets(args.params_file, args.sets);
  recognizer::Params params = sets.locked;
  params.validate();
  scoring::ScoreOptions options;
  if (sets.per_state()) options.force_free = sets.force_free;
  options.tol = args.tol;
  options.allow_nan = args.allow_nan;
  options.columns = column_map(args.input, args.params_file);
  options.bag = bag_options(args.input);
  options.keep_going = args.keep_going;
  options.offset = zero_offset(args.zero_offset);
  options.threads = thread_count(args.threads);
  options.validate();
  scoring::Thresholds thresholds;
  thresholds.min_f1 = args.min_f1;
  thresholds.max_fp_per_hour = args.max_fp_per_hour;
  thresholds.validate();
  OutputPlan plan(args.force);
  plan.logs(paths).input(args.params_file).output(args.json, "--json");
  for (const auto& f : args.input.files()) plan.input(f);
  if (!args.keep_going) {
    check_logs(log::list_logs(paths),
               {.allow_nan = args.allow_nan, .columns = options.columns, .bag = options.bag},
               args.input, nullptr, false, options.threads);
  }

  const scoring::ScoreSummary summary = scoring::score(
      paths, params, options, progress_bar(args.progress, args.keep_going ? "files" : "logs"));
  const auto failed = scoring::check(summary.total, thresholds);
  for (const std::string& e : summary.skipped) write_stream(stderr, "dteach: skipped: " + e + "\n");
  for (const std::string& w : summary.warnings()) write_stream(stderr, "dteach: warning: " + w + "\n");

  std::string report = summary.full_report() + zero_offset_line(options.offset);
  if (failed.empty() && (thresholds.min_f1 || thresholds.max_fp_per_hour)) {
    report += "score: PASS: every threshold holds\n";
  }
  // With JSON on stdout the human report moves to stderr, so stdout stays one JSON document.
  // A failed threshold is a result, not an error: its JSON is committed like a pass's.
  if (!args.json.empty()) plan.stage_text(args.json, summary.to_json());
  plan.commit(report);

  for (const auto& f : failed) {
    write_stream(stderr, "score: FAIL: " + f.figure + " " + scoring::format_number(f.measured) +
                             " " + f.relation + " " + flag_of(f.key) + " " +
                             scoring::format_number(f.limit) + "\n");
  }
  if (!failed.empty()) throw Exit{1};
}

}  // namespace

void register_score(CLI::App& app) {
  auto args = std::make_shared<ScoreArgs>();
  CLI::App* sub = app.add_subcommand(
      "score", "Run the recognizer over labelled logs and score it: precision, recall, F1, "
               "latency, false activations per hour, errors by kind, reason and state");
  sub->add_option("PATH", args->inputs,
                  "Log files (" + std::string(kLogFormats) + ") or directories of them")
      ->required()
      ->type_name("");
  add_params_options(*sub, args->params_file, args->sets, "the paper's Table 2");
  sub->add_option("--tol", args->tol,
                  "How late after a label's end a detection still matches it [s]")
      ->type_name("S")
      ->capture_default_str();
  add_json_option(*sub, args->json, "Also write the results as JSON to FILE ('-' = stdout)");
  sub->add_option("--min-f1", args->min_f1, "Exit 1 when the total F1 is below X")
      ->type_name("X");
  sub->add_option("--max-fp-per-hour", args->max_fp_per_hour,
                  "Exit 1 when false activations per hour exceed X")
      ->type_name("X");
  sub->add_flag("--allow-nan", args->allow_nan,
                "Accept NaN/Inf samples (the recognizer skips them)");
  add_log_input_options(*sub, args->input);
  add_zero_offset_option(*sub, args->zero_offset);
  sub->add_flag("--force", args->force, "Overwrite an existing --json file");
  sub->add_flag("--keep-going", args->keep_going,
                "Report each unreadable file or log on stderr and score the rest (default: the "
                "first one is an error and nothing is scored)");
  add_threads_option(*sub, args->threads,
                     "Logs read and recognized at once (auto: all hardware threads); the output "
                     "does not depend on it");
  add_progress_flag(*sub, args->progress);
  sub->callback([args] { run_score(*args); });
}

}  // namespace dteach::cli
