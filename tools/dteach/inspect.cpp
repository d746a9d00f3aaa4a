// dteach inspect: duration, rate, gaps, NaN/Inf, ranges and labels of logs (options and defaults:
// `dteach inspect --help`).
#include "dteach/log/inspect.hpp"

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

struct InspectArgs {
  std::vector<std::string> inputs;
  std::string json;  ///< empty: text to stdout; "-": JSON to stdout; else JSON file
  bool allow_nan = false;
  LogInputArgs input;
  bool force = false;
};

void run_inspect(const InspectArgs& args) {
  const std::vector<std::filesystem::path> paths(args.inputs.begin(), args.inputs.end());
  // Checked before the (possibly long) pass, so a typo costs nothing and an input never gets
  // replaced by its own report.
  OutputPlan plan(args.force);
  plan.logs(paths).output(args.json, "--json");
  for (const auto& f : args.input.files()) plan.input(f);

  const log::ReadOptions options{.allow_nan = args.allow_nan,
                                 .columns = column_map(args.input),
                                 .bag = bag_options(args.input)};
  const std::vector<log::LogRef> refs = log::list_logs(paths);
  // inspect is for looking at a log: what the checks find is printed, not a reason to stop.
  check_logs(refs, options, args.input, nullptr, /*warn_only=*/true);
  std::vector<log::InspectReport> reports;
  for (const log::LogRef& ref : refs) {
    auto reader = log::open_log(ref, options);
    reports.push_back(log::inspect(*reader));
  }

  // As every command: the text report on stdout, or on stderr when stdout carries the JSON.
  std::string text;
  for (const auto& r : reports) text += (text.empty() ? "" : "\n") + log::to_text(r);
  if (!args.json.empty()) plan.stage_text(args.json, log::to_json(reports));
  plan.commit(text);
}

}  // namespace

void register_inspect(CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* sub = app.add_subcommand(
      "inspect",
      "Summarise logs: duration, rate and jitter, gaps, NaN/Inf, per-joint ranges, labels");
  sub->add_option("PATH", args->inputs,
                  "Log files (" + std::string(kLogFormats) + ") or directories of them")
      ->required()
      ->type_name("");
  add_json_option(*sub, args->json, "Write a JSON array of reports to FILE ('-' = stdout)");
  sub->add_flag("--allow-nan", args->allow_nan, "Accept NaN/Inf samples (they are counted)");
  add_log_input_options(*sub, args->input);
  sub->add_flag("--force", args->force, "Overwrite an existing --json file");
  sub->callback([args] { run_inspect(*args); });
}

}  // namespace dteach::cli
