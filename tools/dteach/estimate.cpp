// dteach estimate (options and defaults: `dteach estimate --help`).
//
// Fills every log's tau_ext from its q, dq, tau_J with the robot model (default: the built-in
// Panda) and writes the logs, otherwise unchanged, to OUT (one HDF5 file, or one CSV log). A motor
// log (tagged dteach_log_kind: motor, docs/identification.md) is copied unchanged.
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
#include "dteach/estimator/estimator.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct EstimateArgs {
  fs::path input;
  fs::path output;
  ModelArgs model;
  std::string method = "momentum";
  std::vector<double> gain;
  bool no_friction = false;
  bool allow_nan = false;
  LogInputArgs log_input;
  bool force = false;
  std::string compression;  ///< --compression
};

void run_estimate(const EstimateArgs& args) {
  // Output checks first, so a typo costs no computation and --force never replaces an input.
  const LogTarget kind = log_target(args.output, {LogTarget::hdf5, LogTarget::csv});
  const std::vector<fs::path> paths{args.input};
  const std::vector<log::LogRef> refs = log::list_logs(paths);
  if (refs.empty()) throw InputError("input '" + args.input.string() + "': contains no logs");
  for (size_t i = 0; i < refs.size(); ++i) {
    const auto& r = refs[i];
    // One HDF5 output holds one group per log name: catch a clash before any computation.
    for (size_t j = 0; j < i; ++j) {
      if (refs[j].log == r.log) {
        throw InputError("input '" + args.input.string() + "': two logs are named '" + r.log +
                         "' ('" + refs[j].file.string() + "', '" + r.file.string() +
                         "'); estimate them separately");
      }
    }
  }
  OutputPlan plan(args.force);
  plan.hdf5(hdf5_write_options(args.compression));
  plan.logs(paths).inputs(args.model.files()).log(args.output, kind);
  if (kind == LogTarget::csv && refs.size() != 1) {
    throw ConfigError("output '" + args.output.string() + "' is one CSV log but the input has " +
                      std::to_string(refs.size()) + " logs; write an HDF5 file (.h5) instead");
  }

  estimator::Options options;
  options.method =
      args.method == "static" ? estimator::Method::static_model : estimator::Method::momentum;
  options.friction = !args.no_friction;
  if (!args.gain.empty() && options.method != estimator::Method::momentum) {
    throw ConfigError("--gain applies to --method momentum only");
  }

  std::optional<model::RobotModel> loaded = load_model(args.model);
  const std::string model_note = model_line(loaded);  // before the model is moved out
  const model::RobotModel m = loaded ? std::move(*loaded) : model::RobotModel::panda();
  if (args.gain.size() == 1) {
    options.gain = JointVector::Constant(m.dof(), args.gain.front());
  } else if (!args.gain.empty()) {
    options.gain = Eigen::Map<const JointVector>(args.gain.data(),
                                                 static_cast<Eigen::Index>(args.gain.size()));
  }
  options.validate(m.dof());

  const log::ReadOptions read{.allow_nan = args.allow_nan,
                              .columns = column_map(args.log_input),
                              .bag = bag_options(args.log_input, &m)};
  check_logs(log::list_logs(paths), read, args.log_input, &m);
  std::vector<log::JointLog> logs = log::read_logs(paths, read);
  std::vector<std::string> files;  // read_logs reads list_logs' logs, in its order
  for (const log::LogRef& r : refs) files.push_back(r.file.string());
  const estimator::LogsSummary s = estimator::estimate_logs(m, options, logs, files);
  plan.stage_logs(args.output, logs);
  plan.commit("estimate: " + s.brief_report() + " -> " + args.output.string() + "\n" +
              model_note);
}

}  // namespace

void register_estimate(CLI::App& app) {
  auto args = std::make_shared<EstimateArgs>();
  CLI::App* sub = app.add_subcommand(
      "estimate", "Estimate the contact torques tau_ext of logs from their measured tau_J");
  sub->add_option("LOG", args->input,
                  "A log file (" + std::string(kLogFormats) + ") or a directory of logs")
      ->required()
      ->check(input_path())
      ->type_name("");
  add_output_option(*sub, args->output, "Output: OUT.h5 / OUT.hdf5, or OUT.csv for one log");
  add_compression_option(*sub, args->compression);
  add_model_options(*sub, args->model);
  add_log_input_options(*sub, args->log_input);
  sub->add_option("--method", args->method,
                  "static: g + friction - tau_J (slow motion only); momentum: "
                  "generalized-momentum observer")
      ->check(CLI::Validator(CLI::IsMember({"static", "momentum"})).description(""))
      ->type_name("static|momentum")
      ->capture_default_str();
  sub->add_option("--gain", args->gain,
                  "Observer gain [1/s]: one for every joint or one per joint, comma-separated")
      ->delimiter(',')
      ->type_name("K")
      ->default_str(format_shortest(estimator::Options{}.gains(1)(0)))
      ->allow_extra_args(false);  // one token per --gain, so it cannot swallow LOG
  sub->add_flag("--no-friction", args->no_friction, "Do not subtract the friction model");
  sub->add_flag("--allow-nan", args->allow_nan,
                "Accept NaN/Inf samples (static: those rows become NaN; momentum: every estimate "
                "from the first such row on)");
  sub->add_flag("--force", args->force, "Overwrite an existing output file");
  sub->callback([args] { run_estimate(*args); });
}

}  // namespace dteach::cli
