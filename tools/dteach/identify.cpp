// dteach identify PATH... --init CAL.yaml -o OUT.yaml [--urdf FILE [--base-link L --tip-link L]]
//                 [--what inertial,friction,elasticity] [--holdout PATH...] [--json FILE|-]
//                 [--cutoff HZ] [--friction-model sigmoid|coulomb|stribeck]
//                 [--friction-side auto|motor|link] [--parameterization physical|base]
//                 [--loss none|huber|cauchy] [--loss-scale NM] [--force] [--full-report] [--progress]
// dteach identify PATH... --init CAL.yaml -o PAYLOAD.yaml --payload-only [--payload-inertia]
//                 [--cutoff HZ] [--urdf ...] [--force] [--full-report]
//
// Identifies the dynamic parameters from joint logs (libs/identification identify.hpp,
// docs/identification.md), writes the calibration with them, and reports the residuals on
// held-out logs before and after (identify_report.hpp). With --payload-only every arm parameter
// is held at --init's and only the flange load is fitted (identify_payload.hpp); the output is a
// payload file for `--payload FILE`.
#include "dteach/identification/identify.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/identification/identify_payload.hpp"
#include "dteach/identification/identify_report.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct IdentifyArgs {
  std::vector<fs::path> inputs;
  std::vector<fs::path> holdout;
  fs::path init;
  fs::path output;
  std::string json;  ///< empty: none; "-": stdout (the report then goes to stderr); else a file
  ModelArgs model;   ///< --urdf, --base-link, --tip-link (the calibration is --init)
  LogInputArgs input;
  std::vector<std::string> what = {"inertial", "friction"};
  double cutoff_hz = 15.0;
  std::string friction_model = "sigmoid";
  std::string friction_side = "auto";
  std::string parameterization = "physical";
  std::string loss = "none";
  double loss_scale = 0.1;
  bool force = false;
  bool full_report = false;
  bool progress = false;
  std::string threads = "auto";
  bool payload_only = false;     ///< --payload-only: fit the flange load, the arm held
  bool payload_inertia = false;  ///< --payload-inertia: also its inertia (with --payload-only)
  std::vector<std::string> given;  ///< the options given on the command line (their long names)
};

identification::IdentifyOptions options(const IdentifyArgs& args, const std::string& init_text) {
  namespace id = identification;
  id::IdentifyOptions o;
  o.threads = thread_count(args.threads);
  o.inertial = o.friction = o.elasticity = false;
  for (const std::string& w : args.what) {
    if (w == "inertial") {
      o.inertial = true;
    } else if (w == "friction") {
      o.friction = true;
    } else if (w == "elasticity") {
      o.elasticity = true;
    } else {
      throw ConfigError("--what: '" + w + "' is not one of inertial, friction, elasticity");
    }
  }
  o.filter.cutoff_hz = args.cutoff_hz;
  o.friction_model = args.friction_model == "coulomb"    ? id::FrictionModel::coulomb_viscous
                     : args.friction_model == "stribeck" ? id::FrictionModel::stribeck
                                                         : id::FrictionModel::sigmoid;
  o.friction_side = args.friction_side == "motor"  ? id::FrictionSide::motor
                    : args.friction_side == "link" ? id::FrictionSide::link
                                                   : id::FrictionSide::automatic;
  o.inertial_mode =
      args.parameterization == "base" ? id::InertialMode::base : id::InertialMode::physical;
  o.loss = args.loss == "huber"    ? id::RobustLoss::huber
           : args.loss == "cauchy" ? id::RobustLoss::cauchy
                                   : id::RobustLoss::none;
  o.loss_scale = args.loss_scale;
  // The scale of no robust loss means nothing: given alone it would be silently ignored.
  if (o.loss == id::RobustLoss::none &&
      std::find(args.given.begin(), args.given.end(), "--loss-scale") != args.given.end()) {
    throw ConfigError(
        "--loss-scale applies to --loss huber or cauchy; with --loss none (the "
        "default) there is no scale: give --loss too, or drop --loss-scale");
  }
  o.recognizer_a = id::recognizer_a_of(init_text, "file '" + args.init.string() + "'");
  o.validate();
  return o;
}

model::RobotModel initial_model(const IdentifyArgs& args, const std::string& init_text) {
  const std::string origin = "file '" + args.init.string() + "'";
  return args.model.urdf.empty()
             ? model::RobotModel::panda().with_calibration(
                   model::parse_calibration(init_text, origin), origin)
             : model::RobotModel::from_files(args.model.urdf, args.init, args.model.base_link,
                                             args.model.tip_link);
}

// --payload-only: the arm held at --init, the load on the flange fitted; writes a payload file.
void run_identify_payload(const IdentifyArgs& args) {
  if (!args.holdout.empty() || !args.json.empty()) {
    throw ConfigError("--payload-only: --holdout and --json are not available (the report is the "
                      "summary line; --full-report adds the residuals per joint)");
  }
  // The load fit is one small linear least-squares problem on one thread: the arm fit's options
  // would be silently ignored.
  std::string ignored;
  for (const char* name : {"--what", "--friction-model", "--friction-side", "--parameterization",
                           "--loss", "--loss-scale", "--threads", "--progress"}) {
    if (std::find(args.given.begin(), args.given.end(), name) != args.given.end())
      ignored += (ignored.empty() ? "" : ", ") + std::string(name);
  }
  if (!ignored.empty()) {
    throw ConfigError("--payload-only: " + ignored +
                      " not used by the payload fit (it holds every arm parameter at --init's); "
                      "drop them or drop --payload-only");
  }
  identification::PayloadIdentifyOptions o;
  o.inertia = args.payload_inertia;
  o.filter.cutoff_hz = args.cutoff_hz;
  o.validate();
  const std::string init_text = read_text_file(args.init, "calibration file");
  if (lower_extension(args.output) != ".yaml" && lower_extension(args.output) != ".yml") {
    throw ConfigError("output '" + args.output.string() + "': name a payload YAML file (.yaml)");
  }
  OutputRule rule(args.force);
  rule.add_inputs(log::input_files(args.inputs));
  rule.add_input(args.init);
  rule.add_inputs(args.model.files());
  rule.add_output(args.output, "-o");
  const model::RobotModel init = initial_model(args, init_text);
  const log::ReadOptions read{
      .allow_nan = true, .columns = column_map(args.input), .bag = bag_options(args.input, &init)};
  const std::vector<log::LogRef> refs = log::list_logs(args.inputs);
  check_logs(refs, read, args.input, &init);
  require_channel(refs, read, log::Channel::tau_J, "the payload fit needs the joint torques");
  const std::vector<log::JointLog> logs = log::read_logs(args.inputs, read);
  if (logs.empty()) throw InputError("identify: the inputs contain no logs");
  const identification::PayloadIdentifySummary s = identification::IdentifyPayload(o, init, logs);
  std::vector<std::string> names;
  for (const auto& p : args.inputs) names.push_back(p.string());
  OutputSet outs;
  write_text_file_atomic(outs.add(args.output),
                         identification::payload_yaml(s, names, args.init.string()));
  std::string text = args.full_report ? s.full_report() : s.brief_report();
  if (!args.full_report) {
    for (const std::string& w : s.warnings) text += "warning: " + w + "\n";
  }
  text += "wrote " + args.output.string() + " (use: --payload " + args.output.string() + ")\n";
  write_stream(stdout, text);
  outs.commit();
}

void run_identify(const IdentifyArgs& args) {
  if (args.payload_only) {
    run_identify_payload(args);
    return;
  }
  if (args.payload_inertia) throw ConfigError("--payload-inertia: needs --payload-only");
  const std::string init_text = read_text_file(args.init, "calibration file");
  const identification::IdentifyOptions o = options(args, init_text);
  const bool json_stdout = args.json == "-";
  const bool json_file = !args.json.empty() && !json_stdout;

  // Outputs are checked before any computation; none may be an input.
  if (lower_extension(args.output) != ".yaml" && lower_extension(args.output) != ".yml") {
    throw ConfigError("output '" + args.output.string() +
                      "': name a calibration YAML file (.yaml)");
  }
  // The training and held-out logs are two lists (a file may be in both: nothing counts twice).
  OutputRule rule(args.force);
  rule.add_inputs(log::input_files(args.inputs));
  rule.add_inputs(log::input_files(args.holdout));
  rule.add_input(args.init);
  rule.add_inputs(args.model.files());
  rule.add_output(args.output, "-o");
  if (!args.json.empty()) rule.add_output(args.json, "--json");

  const model::RobotModel init = initial_model(args, init_text);
  const log::ReadOptions read{
      .allow_nan = true, .columns = column_map(args.input), .bag = bag_options(args.input, &init)};
  const std::vector<log::LogRef> refs = log::list_logs(args.inputs);
  check_logs(refs, read, args.input, &init);
  require_channel(refs, read, log::Channel::tau_J, "identification needs the joint torques");
  // Before the fit, which may take minutes.
  if (!args.holdout.empty()) {
    const std::vector<log::LogRef> hold_refs = log::list_logs(args.holdout);
    require_channel(hold_refs, read, log::Channel::tau_J,
                    "held-out residuals need the joint torques");
    // Allowed (one file may be all a user has), but its "held-out" residuals are in-sample.
    for (const log::LogRef& h : hold_refs) {
      for (const log::LogRef& r : refs) {
        std::error_code ec;
        if (h.log == r.log && fs::equivalent(h.file, r.file, ec)) {
          std::fprintf(stderr,
                       "dteach: warning: held-out log '%s' in '%s' is also a training log: its "
                       "held-out residuals are not independent of the fit\n",
                       h.log.c_str(), h.file.string().c_str());
          break;
        }
      }
    }
  }
  const std::vector<log::JointLog> logs = log::read_logs(args.inputs, read);
  if (logs.empty()) throw InputError("identify: the inputs contain no logs");
  const identification::IdentifySummary s = identification::Identify(o, init, logs, progress_bar(args.progress, "solves"));

  std::optional<identification::HoldoutReport> holdout;
  if (!args.holdout.empty()) {
    const std::vector<log::JointLog> hold = log::read_logs(args.holdout, read);
    holdout = identification::evaluate_holdout(o, init, s, hold);
  }
  const identification::HoldoutReport* h = holdout ? &*holdout : nullptr;
  std::string text = identification::report_text(s, args.full_report, h);
  identification::CalibrationProvenance from{{}, args.init.string(), init_text};
  for (const auto& p : args.inputs) from.logs.push_back(p.string());
  OutputSet outs;
  write_text_file_atomic(outs.add(args.output), identification::calibration_yaml(s, from));
  const std::string json = args.json.empty() ? "" : identification::report_json(s, h);
  if (json_file) write_text_file_atomic(outs.add(args.json), json);
  text += "wrote " + args.output.string() + (json_file ? " and " + args.json : "") + "\n";
  // With JSON on stdout the report moves to stderr, so stdout stays one JSON document.
  write_stream(json_stdout ? stderr : stdout, text);
  if (json_stdout) write_stdout(json);
  outs.commit();
}

}  // namespace

void register_identify(CLI::App& app) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify", "Identify inertial, friction and elasticity parameters from joint logs (Ceres)");
  sub->add_option("PATH", args->inputs,
                  "Excitation logs (" + std::string(kLogFormats) +
                      ") or "
                      "directories (with their motor logs)")
      ->required()
      ->check(input_path());
  sub->add_option("--init", args->init, "Initial calibration YAML (model: section)")
      ->required()
      ->transform(shipped_file("--init"))
      ->check(input_file())
      ->type_name("FILE");
  add_output_option(*sub, args->output, "Identified calibration YAML");
  add_urdf_options(*sub, args->model);
  add_log_input_options(*sub, args->input);
  sub->add_option("--what", args->what, "Comma-separated: inertial, friction, elasticity")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--holdout", args->holdout, "Held-out logs: residual RMS before and after")
      ->check(input_path())
      ->type_name("PATH");
  add_json_option(*sub, args->json, "JSON report");
  sub->add_option("--cutoff", args->cutoff_hz,
                  "Zero-phase low-pass cut-off before differentiation [Hz]")
      ->capture_default_str();
  sub->add_option("--friction-model", args->friction_model,
                  "sigmoid (Gaz et al. 2019), coulomb (+ viscous + offset), stribeck")
      ->capture_default_str()
      ->check(CLI::IsMember({"sigmoid", "coulomb", "stribeck"}));
  sub->add_option("--friction-side", args->friction_side,
                  "motor (from motor logs), link (in tau_J), auto")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "motor", "link"}));
  sub->add_option("--parameterization", args->parameterization,
                  "physical (log-Cholesky) or base (unconstrained)")
      ->capture_default_str()
      ->check(CLI::IsMember({"physical", "base"}));
  sub->add_option("--loss", args->loss, "Robust loss")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  sub->add_option("--loss-scale", args->loss_scale, "Robust loss scale [Nm]")
      ->capture_default_str();
  sub->add_flag("--force", args->force, "Overwrite existing outputs");
  add_progress_flag(*sub, args->progress);
  add_threads_option(*sub, args->threads,
                     "Threads for the regressor passes (auto: all hardware threads); the results "
                     "do not depend on it");
  sub->add_flag("--payload-only", args->payload_only,
                "Hold every arm parameter at --init's and identify the flange load (mass, CoM; "
                "-o is then a payload file for --payload FILE; docs/identification.md)");
  sub->add_flag("--payload-inertia", args->payload_inertia,
                "With --payload-only: also the load's inertia, when the logs determine it");
  sub->add_flag("--full-report", args->full_report,
                "Print every parameter with its standard deviation");
  sub->callback([args, sub] {
    for (const CLI::Option* o : sub->get_options())
      if (o->count() > 0 && !o->get_lnames().empty()) args->given.push_back("--" + o->get_lnames()[0]);
    run_identify(*args);
  });
}

}  // namespace dteach::cli
