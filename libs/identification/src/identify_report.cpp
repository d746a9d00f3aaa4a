// Reports of an identification (identify_report.hpp): the summary's brief and full reports, the
// terminal and JSON reports of `dteach identify`, the identified calibration file and the
// held-out comparison.
#include "dteach/identification/identify_report.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dteach/core/number.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::identification {

namespace {

std::string vec(const Eigen::VectorXd& v) {
  std::ostringstream o;
  o.precision(4);
  for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? " " : "") << v(i);
  return o.str();
}

nlohmann::json to_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
  return a;
}

double overall(const Eigen::VectorXd& v) {
  return v.size() ? std::sqrt(v.squaredNorm() / static_cast<double>(v.size())) : 0.0;
}

std::string fixed(double v, int digits = 4) { return format_fixed(v, digits); }

}  // namespace

std::string IdentifySummary::brief_report() const {
  std::ostringstream o;
  o.precision(4);
  o << "identify: " << (status == Status::converged ? "converged" : "NO CONVERGENCE") << ", "
    << samples << " contact-free samples at " << rate_hz << " Hz";
  if (inertial_done) {
    o << "; inertial: rank " << base_rank << "/" << inertial_params << ", cond " << condition_number
      << ", tau_J RMS "
      << tau_rms_initial.norm() / std::sqrt(std::max<Eigen::Index>(1, tau_rms_initial.size()))
      << " -> " << tau_rms_final.norm() / std::sqrt(std::max<Eigen::Index>(1, tau_rms_final.size()))
      << " Nm";
  }
  if (friction_done && motor_rms_final.size() > 0) {
    o << "; motor side RMS "
      << motor_rms_initial.norm() / std::sqrt(double(motor_rms_initial.size())) << " -> "
      << motor_rms_final.norm() / std::sqrt(double(motor_rms_final.size())) << " Nm";
  }
  if (elasticity_done) o << "; a = " << recognizer_a << (a_safe ? " is safe" : " is NOT safe");
  if (!warnings.empty()) o << "; " << warnings.size() << " warning(s)";
  return o.str();
}

std::string IdentifySummary::full_report() const {
  std::ostringstream o;
  o.precision(6);
  o << brief_report() << "\n" << message << "\n";
  for (const auto& w : warnings) o << "warning: " << w << "\n";
  if (inertial_done) {
    o << "inertial: " << inertial_termination << "\n";
    o << "  tau_J residual RMS per joint, initial [Nm]: " << vec(tau_rms_initial) << "\n";
    o << "  tau_J residual RMS per joint, final   [Nm]: " << vec(tau_rms_final) << "\n";
  }
  if (motor_rms_final.size() > 0) {
    o << "  motor residual RMS per joint, initial [Nm]: " << vec(motor_rms_initial) << "\n";
    o << "  motor residual RMS per joint, final   [Nm]: " << vec(motor_rms_final) << "\n";
  }
  for (const auto& e : elasticity) {
    o << "  " << e.joint << ": K = " << e.stiffness << " +- " << e.stiffness_sd
      << " Nm/rad, D = " << e.damping << " +- " << e.damping_sd
      << " Nm s/rad, ringing ratio per period measured " << e.attenuation << " (" << e.periods
      << " periods), locked-link model " << e.attenuation_model << "\n";
  }
  if (elasticity_done) {
    o << "  recognizer a = " << recognizer_a << (a_safe ? " exceeds" : " does NOT exceed")
      << " every measured ringing ratio\n";
  }
  o << "parameter, initial, identified, stddev\n";
  for (const auto& p : parameters)
    o << "  " << p.name << ", " << p.initial << ", " << p.value << ", " << p.stddev << "\n";
  if (!base_parameters.empty()) {
    o << "base parameter, initial, identified, stddev\n";
    for (const auto& b : base_parameters)
      o << "  " << b.combination << ", " << b.initial << ", " << b.value << ", " << b.stddev << "\n";
  }
  return o.str();
}

double HoldoutReport::improvement_percent() const {
  return overall(initial.tau_rms) > 0
             ? 100.0 * (1.0 - overall(identified.tau_rms) / overall(initial.tau_rms))
             : 0.0;
}

HoldoutReport evaluate_holdout(const IdentifyOptions& options, const model::RobotModel& initial,
                               const IdentifySummary& summary,
                               std::span<const log::JointLog> logs) {
  const model::RobotModel ident =
      initial.with_calibration(summary.calibration, "identified calibration");
  HoldoutReport r;
  r.initial = evaluate(options, initial, logs);
  r.identified = evaluate(options, ident, logs);
  return r;
}

std::string report_text(const IdentifySummary& s, bool full, const HoldoutReport* holdout) {
  std::string text = full ? s.full_report() : s.brief_report() + "\n";
  if (!full) {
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
  if (holdout) {
    const EvaluationReport& before = holdout->initial;
    const EvaluationReport& after = holdout->identified;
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
    text += "  all     " + fixed(overall(before.tau_rms)) + " -> " + fixed(overall(after.tau_rms)) +
            "      " + fixed(overall(before.tau_ext_rms)) + " -> " +
            fixed(overall(after.tau_ext_rms)) + "  (tau_J residual " +
            fixed(holdout->improvement_percent(), 1) + " % lower)\n";
  }
  return text;
}

std::string report_json(const IdentifySummary& s, const HoldoutReport* holdout) {
  nlohmann::json j;
  j["status"] = s.status == IdentifySummary::Status::converged ? "converged" : "no_convergence";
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
  nlohmann::json base = nlohmann::json::array();
  for (const auto& b : s.base_parameters) {
    base.push_back(
        {{"name", b.name},
         {"combination", b.combination},
         {"initial", b.initial},
         {"value", b.value},
         {"stddev", std::isfinite(b.stddev) ? nlohmann::json(b.stddev) : nlohmann::json()}});
  }
  j["base_parameters"] = base;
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
  if (holdout) {
    const EvaluationReport& before = holdout->initial;
    const EvaluationReport& after = holdout->identified;
    j["holdout"] = {{"samples", after.samples},
                    {"tau_rms_initial", to_json(before.tau_rms)},
                    {"tau_rms_identified", to_json(after.tau_rms)},
                    {"tau_ext_rms_initial", to_json(before.tau_ext_rms)},
                    {"tau_ext_rms_identified", to_json(after.tau_ext_rms)},
                    {"motor_rms_initial", to_json(before.motor_rms)},
                    {"motor_rms_identified", to_json(after.motor_rms)},
                    {"improvement_percent", holdout->improvement_percent()}};
  }
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

std::string calibration_yaml(const IdentifySummary& s, const CalibrationProvenance& from) {
  const std::string origin = "file '" + from.init_file + "'";
  const YAML::Node root = yaml::parse(from.init_text, origin);
  // The model section is the identified one; the others belong to other components (the
  // recognizer's parameters, the controller's gains, a tuning provenance) and stay as they were.
  std::string kept;
  for (const auto& [key, node] : yaml::entries(root, origin, "")) {
    if (key == "model") continue;
    YAML::Emitter e;
    e << YAML::BeginMap << YAML::Key << key << YAML::Value << node << YAML::EndMap;
    if (!e.good()) yaml::fail(origin, node, key, "cannot be copied: " + e.GetLastError());
    kept += std::string(e.c_str()) + "\n";
  }
  std::string yaml = "# Identified by dteach identify (docs/identification.md) from:\n";
  for (const auto& p : from.logs) yaml += "#   " + p + "\n";
  yaml += "# starting at " + from.init_file + "; " + s.brief_report() + "\n";
  yaml += model::to_yaml(s.calibration);
  if (!kept.empty()) {
    yaml += "# The other sections of " + from.init_file + ", values as they were (without its "
            "comments):\n" + kept;
  }
  return yaml;
}

double recognizer_a_of(const std::string& calibration_text, const std::string& origin) {
  const YAML::Node root = yaml::parse(calibration_text, origin);
  if (!root.IsMap() || !yaml::find(root, "recognizer", origin, "")) return 0.0;
  return recognizer::parse_params(calibration_text, origin).a;
}

}  // namespace dteach::identification
