// dteach recognize LOG...: run the double-tap recognizer and list every candidate's outcome.
#include <cstdio>
#include <filesystem>

#include "dteach/core/atomic_file.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/recognizer/report.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {
struct RecognizeArgs {
  std::vector<std::filesystem::path> paths;
  std::filesystem::path params_file;
  std::vector<std::string> sets;
  std::string json_out;
  std::string csv_out;
  std::string log_name;
  bool allow_nan = false;
};

void emit(const std::string& target, const std::string& text,
          const std::vector<std::filesystem::path>& inputs) {
  if (target == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
  } else {
    ensure_not_an_input(target, inputs);
    write_text_file_atomic(target, text);
  }
}
}  // namespace

void register_recognize(CLI::App& app) {
  auto args = std::make_shared<RecognizeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "recognize",
      "Run the double-tap recognizer on logs; list detections and rejections with reasons");
  cmd->add_option("LOG", args->paths, "HDF5 or CSV log files, or directories of them")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--params", args->params_file, "calibration YAML (default: paper Table 2)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", args->sets,
                  "override a parameter, e.g. --set a=0.8 --set c1=8,8,4,4,2,2,1");
  cmd->add_option("--log", args->log_name, "only the log with this name");
  cmd->add_option("--json", args->json_out, "write events as JSON to this file ('-' = stdout)");
  cmd->add_option("--csv", args->csv_out, "write events as CSV to this file ('-' = stdout)");
  cmd->add_flag("--allow-nan", args->allow_nan, "accept NaN/Inf samples (they are skipped)");
  cmd->callback([args] {
    recognizer::Params params = recognizer_params(args->params_file, args->sets);
    params.validate();
    std::vector<recognizer::LogEvents> results;
    for (const auto& ref : log::list_logs(args->paths)) {
      if (!args->log_name.empty() && ref.log != args->log_name) continue;
      auto reader = log::open_log(ref, {.allow_nan = args->allow_nan});
      results.push_back({ref.file.string(), ref.log, recognizer::recognize(*reader, params)});
    }
    if (results.empty())
      throw InputError("no log named '" + args->log_name + "' in the given paths");
    const bool quiet_text = args->json_out == "-" || args->csv_out == "-";
    if (!quiet_text) std::fputs(recognizer::events_text(results).c_str(), stdout);
    if (!args->json_out.empty())
      emit(args->json_out, recognizer::events_json(results, params), args->paths);
    if (!args->csv_out.empty()) emit(args->csv_out, recognizer::events_csv(results), args->paths);
  });
}

}  // namespace dteach::cli
