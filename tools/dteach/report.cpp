// dteach report PATH... -o report.html: one self-contained interactive HTML page of logs,
// datasets and teach / replay output directories (libs/report, docs/report.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/behavior/defaults.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/report/report.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"
#include "version.hpp"

namespace dteach::cli {

namespace {

struct ReportArgs {
  std::vector<std::filesystem::path> paths;
  std::string output;
  std::string params_file;
  std::vector<std::string> sets;
  bool allow_nan = false;
  LogInputArgs input;
  bool force = false;
};

void run_report(const ReportArgs& args) {
  if (!report::have_uplot()) {
    throw ConfigError("report: built without uPlot: run scripts/setup and reconfigure");
  }
  report::Options o;
  // Per-state sets (recognizer.locked / force_free): as `dteach score`, each candidate of a log
  // with a state channel is taken from the set of the state it began in.
  const recognizer::ParamSets sets = recognizer_param_sets(args.params_file, args.sets);
  o.params = sets.locked;
  if (sets.per_state()) o.force_free = sets.force_free;
  if (args.params_file.empty()) {
    o.session_params = recognizer_params("", args.sets, behavior::default_recognizer_params());
  } else {
    // The file is the same for both: its advisories were printed once, above.
    o.session_params = sets.locked;
    if (sets.per_state()) o.session_force_free = sets.force_free;
  }
  o.read = {.allow_nan = args.allow_nan, .columns = column_map(args.input, args.params_file)};
  o.generator = cli::version();
  o.validate();
  std::vector<report::Source> sources;
  std::vector<log::LogRef> refs;
  for (const auto& p : args.paths) {
    sources.push_back(report::classify(p));
    refs.insert(refs.end(), sources.back().logs.begin(), sources.back().logs.end());
  }
  OutputPlan plan(args.force);
  plan.logs(args.paths).input(args.params_file);
  for (const auto& f : args.input.files()) plan.input(f);
  plan.output(args.output);
  check_logs(refs, o.read, args.input);

  const report::Page page = report::build_page(sources, o);
  plan.stage_text(args.output, page.html);
  const auto& s = page.stats;
  if (s.locked_only > 0) {
    // One note for the page, not one per log.
    note_locked_only(s.locked_only, s.logs, s.first_locked_only);
  }
  char mb[32];
  std::snprintf(mb, sizeof mb, "%.2f", static_cast<double>(s.bytes) / 1e6);
  plan.commit("report: " + std::to_string(s.logs) + " logs, " + std::to_string(s.samples) +
              " samples drawn as " + std::to_string(s.rows) + " rows, " +
              std::to_string(s.candidates) + " candidates, " + std::to_string(s.false_negatives) +
              " FN; wrote " + args.output + " (" + mb + " MB)\n");
}

}  // namespace

void register_report(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "One self-contained interactive HTML page: forces, detections with reasons, "
                "states, labels, scores (logs, datasets, teach/replay output directories)");
  cmd->add_option("PATH", args->paths,
                  "Log files, directories of logs, or teach / replay output directories")
      ->required()
      ->check(input_path())
      ->type_name("");
  add_output_option(*cmd, args->output, "The HTML page to write");
  add_params_options(*cmd, args->params_file, args->sets,
                     "the paper's Table 2; for teach/replay directories the behaviour's, "
                     "calibration/panda-sim.yaml");
  cmd->add_flag("--allow-nan", args->allow_nan, "Accept NaN/Inf samples (the recognizer skips them)");
  add_log_input_options(*cmd, args->input);
  cmd->add_flag("--force", args->force, "Overwrite an existing output file");
  cmd->callback([args] { run_report(*args); });
}

}  // namespace dteach::cli
