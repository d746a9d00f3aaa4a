// dteach identify PATH... --init CAL.yaml -o OUT.yaml [--urdf FILE [--base-link L --tip-link L]]
//                 [--what inertial,friction,elasticity] [--holdout PATH...] [--json REPORT]
//                 [--cutoff HZ] [--friction-model sigmoid|coulomb|stribeck]
//                 [--friction-side auto|motor|link] [--parameterization physical|base]
//                 [--loss none|huber|cauchy] [--loss-scale NM] [--force] [--full-report]
//
// Identifies the dynamic parameters from joint logs (libs/tuning identify.hpp,
// docs/identification.md), writes the calibration with them, and reports the residuals on
// held-out logs before and after.
#include "dteach/identification/identify.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct IdentifyArgs {
  std::vector<fs::path> inputs;
  std::vector<fs::path> holdout;
  fs::path init;
  fs::path output;
  std::string json;
  std::string urdf;
  std::string base_link = "panda_link0";
  std::string tip_link = "panda_link8";
  std::vector<std::string> what = {"inertial", "friction"};
  double cutoff_hz = 15.0;
  std::string friction_model = "sigmoid";
  std::string friction_side = "auto";
  std::string parameterization = "physical";
  std::string loss = "none";
  double loss_scale = 0.1;
  bool force = false;
  bool full_report = false;
};


nlohmann::json to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

double overall(const Eigen::VectorXd& v) {
  return v.size() ? std::sqrt(v.squaredNorm() / static_cast<double>(v.size())) : 0.0;
}

std::string fixed(double v, int digits = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// The recognizer's `a` from the init file's recognizer: section when it has one.
double recognizer_a(const fs::path& init) {
  std::istringstream in(read_text_file(init, "calibration file"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("recognizer:", 0) == 0) return recognizer::load_params(init).a;
  }
  return 0.0;  // Table 2's 0.99
}

void run_identify(const IdentifyArgs& args) {
  identification::IdentifyOptions o;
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
  o.friction_model = args.friction_model == "coulomb"    ? identification::FrictionModel::coulomb_viscous
                     : args.friction_model == "stribeck" ? identification::FrictionModel::stribeck
                                                         : identification::FrictionModel::sigmoid;
  o.friction_side = args.friction_side == "motor"  ? identification::FrictionSide::motor
                    : args.friction_side == "link" ? identification::FrictionSide::link
                                                   : identification::FrictionSide::automatic;
  o.inertial_mode =
      args.parameterization == "base" ? identification::InertialMode::base : identification::InertialMode::physical;
  o.loss = args.loss == "huber"    ? identification::RobustLoss::huber
           : args.loss == "cauchy" ? identification::RobustLoss::cauchy
                                   : identification::RobustLoss::none;
  o.loss_scale = args.loss_scale;
  o.recognizer_a = recognizer_a(args.init);
  o.validate();

  // Outputs are checked before any computation; none may be an input.
  if (lower_extension(args.output) != ".yaml" && lower_extension(args.output) != ".yml") {
    throw ConfigError("output '" + args.output.string() +
                      "': name a calibration YAML file (.yaml)");
  }
  std::vector<fs::path> logs_in = args.inputs;
  logs_in.insert(logs_in.end(), args.holdout.begin(), args.holdout.end());
  OutputRule rule(args.force);
  rule.add_inputs(log::input_files(logs_in));
  rule.add_input(args.init);
  if (!args.urdf.empty()) rule.add_input(args.urdf);
  rule.add_output(args.output, "-o");
  if (!args.json.empty()) rule.add_output(args.json, "--json");

  const model::Calibration init_cal = model::load_calibration(args.init);
  const model::RobotModel init =
      args.urdf.empty()
          ? model::RobotModel::panda().with_calibration(init_cal,
                                                        "file '" + args.init.string() + "'")
          : model::RobotModel::from_files(args.urdf, args.init, args.base_link, args.tip_link);
  const std::vector<log::JointLog> logs = log::read_logs(args.inputs, {.allow_nan = true});
  if (logs.empty()) throw InputError("identify: the inputs contain no logs");
  const identification::IdentifySummary s = identification::Identify(o, init, logs);
  const model::RobotModel ident = init.with_calibration(s.calibration, "identified calibration");

  std::string text = args.full_report ? s.full_report() : s.brief_report() + "\n";
  if (!args.full_report) {
    for (const auto& w : s.warnings) text += "warning: " + w + "\n";
    for (const auto& e : s.elasticity) {
      text += "  " + e.joint + ": K " + fixed(e.stiffness, 1) + " Nm/rad, D " +
              fixed(e.damping, 3) + " Nm s/rad, ringing ratio per period " +
              fixed(e.attenuation, 3) + " (model " + fixed(e.attenuation_model, 3) + ")\n";
    }
    if (s.elasticity_done) {
      text += "recognizer a = " + fixed(s.recognizer_a, 3) +
              (s.a_safe ? ": safe (exceeds every measured ringing ratio)\n"
                        : ": NOT safe (a measured ringing ratio reaches it: raise a)\n");
    }
  }
  nlohmann::json j;
  j["status"] =
      s.status == identification::IdentifySummary::Status::converged ? "converged" : "no_convergence";
  j["message"] = s.message;
  j["samples"] = s.samples;
  j["rate_hz"] = s.rate_hz;
  j["warnings"] = s.warnings;
  j["condition_number"] = s.condition_number;
  j["base_rank"] = s.base_rank;
  j["inertial_params"] = s.inertial_params;
  j["train"] = {{"tau_rms_initial", to_json(s.tau_rms_initial)},
                {"tau_rms_final", to_json(s.tau_rms_final)},
                {"motor_rms_initial", to_json(s.motor_rms_initial)},
                {"motor_rms_final", to_json(s.motor_rms_final)}};
  nlohmann::json params = nlohmann::json::array();
  for (const auto& p : s.parameters) {
    params.push_back(
        {{"name", p.name},
         {"initial", p.initial},
         {"value", p.value},
         {"stddev", std::isfinite(p.stddev) ? nlohmann::json(p.stddev) : nlohmann::json()}});
  }
  j["parameters"] = params;
  if (s.elasticity_done) {
    nlohmann::json el = nlohmann::json::array();
    for (const auto& e : s.elasticity) {
      el.push_back({{"joint", e.joint},
                    {"stiffness", e.stiffness},
                    {"stiffness_sd", e.stiffness_sd},
                    {"damping", e.damping},
                    {"damping_sd", e.damping_sd},
                    {"attenuation", std::isfinite(e.attenuation) ? nlohmann::json(e.attenuation)
                                                                 : nlohmann::json()},
                    {"periods", e.periods},
                    {"attenuation_model", e.attenuation_model}});
    }
    j["elasticity"] = el;
    j["recognizer_a"] = s.recognizer_a;
    j["a_safe"] = s.a_safe;
  }
  if (!args.holdout.empty()) {
    const std::vector<log::JointLog> hold = log::read_logs(args.holdout, {.allow_nan = true});
    const identification::EvaluationReport before = identification::evaluate(o, init, hold);
    const identification::EvaluationReport after = identification::evaluate(o, ident, hold);
    text += "held-out (" + std::to_string(after.samples) +
            " contact-free samples), per joint RMS [Nm], initial -> identified:\n";
    text += "  joint   tau_J residual        tau_ext (momentum observer)\n";
    for (Eigen::Index k = 0; k < before.tau_rms.size(); ++k) {
      text += "  " + std::to_string(k + 1) + "       " + fixed(before.tau_rms(k)) + " -> " +
              fixed(after.tau_rms(k)) + "      " + fixed(before.tau_ext_rms(k)) + " -> " +
              fixed(after.tau_ext_rms(k)) + "\n";
    }
    if (after.motor_rms.size() > 0) {
      text += "  motor side (tau_m - tau_J - B ddtheta - tau_f), all joints: " +
              fixed(overall(before.motor_rms)) + " -> " + fixed(overall(after.motor_rms)) + "\n";
    }
    const double imp = overall(before.tau_rms) > 0
                           ? 100.0 * (1.0 - overall(after.tau_rms) / overall(before.tau_rms))
                           : 0.0;
    text += "  all     " + fixed(overall(before.tau_rms)) + " -> " + fixed(overall(after.tau_rms)) +
            "      " + fixed(overall(before.tau_ext_rms)) + " -> " +
            fixed(overall(after.tau_ext_rms)) + "  (tau_J residual " + fixed(imp, 1) +
            " % lower)\n";
    j["holdout"] = {{"samples", after.samples},
                    {"tau_rms_initial", to_json(before.tau_rms)},
                    {"tau_rms_identified", to_json(after.tau_rms)},
                    {"tau_ext_rms_initial", to_json(before.tau_ext_rms)},
                    {"tau_ext_rms_identified", to_json(after.tau_ext_rms)},
                    {"motor_rms_initial", to_json(before.motor_rms)},
                    {"motor_rms_identified", to_json(after.motor_rms)},
                    {"improvement_percent", imp}};
  }
  std::string yaml = "# Identified by dteach identify (docs/identification.md) from:\n";
  for (const auto& p : args.inputs) yaml += "#   " + p.string() + "\n";
  yaml += "# starting at " + args.init.string() + "; " + s.brief_report() + "\n";
  yaml += model::to_yaml(s.calibration);
  OutputSet outs;
  write_text_file_atomic(outs.add(args.output), yaml);
  if (!args.json.empty()) write_text_file_atomic(outs.add(args.json), j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  text += "wrote " + args.output.string() + (args.json.empty() ? "" : " and " + args.json) + "\n";
  write_stdout(text);
  outs.commit();
}

}  // namespace

void register_identify(CLI::App& app) {
  auto args = std::make_shared<IdentifyArgs>();
  CLI::App* sub = app.add_subcommand(
      "identify", "Identify inertial, friction and elasticity parameters from joint logs (Ceres)");
  sub->add_option("PATH", args->inputs,
                  "Excitation logs: HDF5 files, CSV logs or directories (with their motor logs)")
      ->required()
      ->check(CLI::ExistingPath);
  sub->add_option("--init", args->init, "Initial calibration YAML (model: section)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("-o,--output", args->output, "Identified calibration YAML")->required();
  CLI::Option* urdf =
      sub->add_option("--urdf", args->urdf, "Robot URDF (default: the built-in Panda)")
          ->check(CLI::ExistingFile);
  sub->add_option("--base-link", args->base_link, "Chain base link in --urdf")
      ->capture_default_str()
      ->needs(urdf);
  sub->add_option("--tip-link", args->tip_link, "Chain tip link in --urdf")
      ->capture_default_str()
      ->needs(urdf);
  sub->add_option("--what", args->what, "Comma-separated: inertial, friction, elasticity")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--holdout", args->holdout, "Held-out logs: residual RMS before and after")
      ->check(CLI::ExistingPath);
  sub->add_option("--json", args->json, "Write a JSON report");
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
  sub->add_flag("--full-report", args->full_report,
                "Print every parameter with its standard deviation");
  sub->callback([args] { run_identify(*args); });
}

}  // namespace dteach::cli
