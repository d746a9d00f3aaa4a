// dteach recognize LOG...: run the double-tap recognizer and list every candidate's outcome.
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "dteach/log/io.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/report.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/scoring/recognize_sets.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {
struct RecognizeArgs {
  std::vector<std::filesystem::path> paths;
  std::string params_file;
  std::vector<std::string> sets;
  std::string json_out;
  std::string csv_out;
  std::string log_name;
  bool allow_nan = false;
  LogInputArgs input;
  std::string zero_offset = "none";
  bool force = false;
};

/// The JSON of events_json() plus, with per-state sets, `params_force_free` (the force-free
/// set, as events_json() writes a set) and each log's `per_state` (whether its candidates were
/// taken per state: it has a state channel). Without per-state sets exactly events_json().
std::string events_json_by_state(const std::vector<recognizer::LogEvents>& results,
                                 const recognizer::ParamSets& sets,
                                 const std::vector<bool>& per_state) {
  std::string text = recognizer::events_json(results, sets.locked);
  if (!sets.per_state()) return text;
  nlohmann::json doc = nlohmann::json::parse(text);
  doc["params_force_free"] =
      nlohmann::json::parse(recognizer::events_json({}, sets.force_free))["params"];
  for (std::size_t i = 0; i < per_state.size(); ++i) doc["logs"][i]["per_state"] = per_state[i];
  return doc.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void run_recognize(const RecognizeArgs& args) {
  OutputPlan plan(args.force);
  plan.logs(args.paths).input(args.params_file);
  plan.output(args.json_out, "--json").output(args.csv_out, "--csv");
  for (const auto& f : args.input.files()) plan.input(f);

  // Per-state sets (recognizer.locked / force_free): as `dteach score`, each candidate is taken
  // from the set of the state it began in (scoring::recognize_by_state).
  const recognizer::ParamSets sets = recognizer_param_sets(args.params_file, args.sets);
  sets.locked.validate();
  if (sets.per_state()) sets.validate();
  const recognizer::OffsetParams offset = zero_offset(args.zero_offset);
  const log::ReadOptions read{.allow_nan = args.allow_nan,
                              .columns = column_map(args.input, args.params_file),
                              .bag = bag_options(args.input)};
  std::vector<log::LogRef> refs;
  for (const auto& ref : log::list_logs(args.paths)) {
    if (args.log_name.empty() || ref.log == args.log_name) refs.push_back(ref);
  }
  check_logs(refs, read, args.input);
  std::vector<recognizer::LogEvents> results;
  std::vector<bool> per_state;
  std::vector<const log::LogRef*> without_state;
  for (const auto& ref : refs) {
    auto reader = log::open_log(ref, read);
    scoring::StateRun run = scoring::recognize_by_state(
        *reader, [&] { return log::open_log(ref, read); }, sets, 65536, offset);
    results.push_back({ref.file.string(), ref.log, std::move(run.result)});
    per_state.push_back(run.per_state);
    if (sets.per_state() && !run.per_state) without_state.push_back(&ref);
  }
  if (results.empty())
    throw InputError("no log named '" + args.log_name + "' in the given paths");
  if (!without_state.empty()) {
    // One note for the run, not one per log: a dataset of plain logs would repeat it.
    const log::LogRef& first = *without_state.front();
    note_locked_only(without_state.size(), results.size(),
                     "file '" + first.file.string() + "', log '" + first.log + "'");
  }

  plan.stage_text(args.json_out, events_json_by_state(results, sets, per_state));
  plan.stage_text(args.csv_out, recognizer::events_csv(results));
  // With an event list on stdout the text list goes to stderr (OutputPlan::commit), as every
  // command's report does, so stdout stays that one document.
  const std::string sets_line =
      sets.per_state() ? "params: per-state sets: candidates that began in force_free decided by "
                         "the recognizer.force_free set, the others by the locked set\n"
                       : std::string();
  plan.commit(recognizer::events_text(results) + sets_line + zero_offset_line(offset));
}
}  // namespace

void register_recognize(CLI::App& app) {
  auto args = std::make_shared<RecognizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "recognize",
      "Run the double-tap recognizer on logs; list detections and rejections with reasons");
  cmd->add_option("PATH", args->paths,
                  "Log files (" + std::string(kLogFormats) + ") or directories of them")
      ->required()
      ->check(input_path())
      ->type_name("");
  add_params_options(*cmd, args->params_file, args->sets, "the paper's Table 2");
  cmd->add_option("--log", args->log_name, "Only the log with this name")->type_name("NAME");
  add_json_option(*cmd, args->json_out, "Write the events as JSON to FILE ('-' = stdout)");
  cmd->add_option("--csv", args->csv_out, "Write the events as CSV to FILE ('-' = stdout)")
      ->type_name("FILE|-");
  cmd->add_flag("--allow-nan", args->allow_nan, "Accept NaN/Inf samples (they are skipped)");
  add_log_input_options(*cmd, args->input);
  add_zero_offset_option(*cmd, args->zero_offset);
  cmd->add_flag("--force", args->force, "Overwrite existing --json / --csv files");
  cmd->callback([args] { run_recognize(*args); });
}

}  // namespace dteach::cli
