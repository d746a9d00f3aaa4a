// dteach convert INPUT -o OUTPUT [--log NAME] [--allow-nan] [--force]
//
// The flags become log::ConvertOptions; log::Convert plans (direction, per-log targets, the
// output rule) and carries out the conversion (dteach/log/convert.hpp). Nothing is printed on
// success; a refusal or a bad log is one located line from main, exit 2.
#include "dteach/log/convert.hpp"

#include <memory>
#include <string>

#include "subcommands.hpp"

namespace dteach::cli {

namespace {

struct ConvertArgs {
  std::string input;
  std::string output;
  std::string log;  ///< empty: every log of the input
  bool allow_nan = false;
  LogInputArgs log_input;
  bool force = false;
  std::string compression;  ///< --compression
  const CLI::Option* compression_opt = nullptr;
  bool plain = false;
};

void run_convert(const ConvertArgs& args) {
  log::ConvertOptions options;
  options.input = args.input;
  options.output = args.output;
  options.log = args.log;
  options.allow_nan = args.allow_nan;
  options.columns = column_map(args.log_input);
  options.bag = bag_options(args.log_input);
  options.force = args.force;
  options.plain = args.plain;
  options.hdf5 = hdf5_write_options(args.compression);
  const log::ConvertPlan plan = log::PlanConvert(options);
  if (plan.to == log::Format::csv && args.compression_opt->count() > 0) {
    throw ConfigError("--compression is for HDF5 outputs; this run writes CSV ('" + args.output +
                      "'): drop it");
  }
  std::vector<log::LogRef> refs;
  for (const auto& item : plan.items) refs.push_back(item.source);
  check_logs(refs, {.allow_nan = args.allow_nan, .columns = options.columns, .bag = options.bag},
             args.log_input);
  static_cast<void>(log::Convert(plan));
}

}  // namespace

void register_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* sub = app.add_subcommand(
      "convert", "Convert CSV logs to one HDF5 file, or HDF5 logs to CSV (lossless)");
  sub->add_option("input", args->input,
                  "A log file (" + std::string(kLogFormats) + ") or a directory of logs")
      ->required()
      ->check(input_path());
  add_output_option(*sub, args->output,
                    "Output: *.h5 for CSV input; *.csv or a directory for HDF5 input", "FILE|DIR/");
  args->compression_opt = add_compression_option(*sub, args->compression);
  sub->add_option("--log", args->log, "Convert only the log with this name")->type_name("NAME");
  sub->add_flag("--allow-nan", args->allow_nan, "Accept NaN/Inf samples (kept as they are)");
  add_log_input_options(*sub, args->log_input);
  sub->add_flag("--force", args->force, "Overwrite existing output files");
  sub->add_flag("--plain", args->plain,
                "CSV output with the header row only, no '# key: value' preamble (PlotJuggler, "
                "spreadsheets; docs/formats.md)");
  sub->callback([args] { run_convert(*args); });
}

}  // namespace dteach::cli
