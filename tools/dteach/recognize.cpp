// dteach recognize LOG...: run the double-tap recognizer and list every candidate's outcome.
#include <cstdio>
#include <filesystem>

#include "dteach/log/io.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/report.hpp"
#include "dteach/scoring/recognize.hpp"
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

void run_recognize(const RecognizeArgs& args) {
  OutputPlan plan(args.force);
  plan.logs(args.paths).input(args.params_file);
  plan.output(args.json_out, "--json").output(args.csv_out, "--csv");
  for (const auto& f : args.input.files()) plan.input(f);

  recognizer::Params params = recognizer_params(args.params_file, args.sets);
  params.validate();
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
  for (const auto& ref : refs) {
    auto reader = log::open_log(ref, read);
    results.push_back({ref.file.string(), ref.log, scoring::recognize(*reader, params, 65536, offset)});
  }
  if (results.empty())
    throw InputError("no log named '" + args.log_name + "' in the given paths");

  plan.stage_text(args.json_out, recognizer::events_json(results, params));
  plan.stage_text(args.csv_out, recognizer::events_csv(results));
  // With an event list on stdout the text list is left out, so stdout stays that one document.
  plan.commit(args.json_out == "-" || args.csv_out == "-"
                  ? std::string()
                  : recognizer::events_text(results) + zero_offset_line(offset));
}
}  // namespace

void register_recognize(CLI::App& app) {
  auto args = std::make_shared<RecognizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "recognize",
      "Run the double-tap recognizer on logs; list detections and rejections with reasons");
  cmd->add_option("PATH", args->paths, "Log files (.h5, .hdf5, .csv) or directories of them")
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
