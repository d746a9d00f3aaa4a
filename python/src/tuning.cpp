// dteach.tune (tuning::Tune) and dteach.identify (identification::Identify), with the files the
// commands write: the calibration YAML and the JSON report (as a dict).
#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/identify_report.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_search.hpp"

namespace dteach::python {

namespace {

namespace fs = std::filesystem;

/// Logs given as Log objects, or nullopt for paths.
std::optional<std::vector<log::JointLog>> logs_in_memory(const py::handle& logs) {
  std::vector<log::JointLog> out;
  if (py::isinstance<PyLog>(logs)) {
    out.push_back(*logs.cast<const PyLog&>().log);
    return out;
  }
  if (py::isinstance<py::str>(logs) || !py::isinstance<py::sequence>(logs)) return std::nullopt;
  for (const py::handle& l : logs) {
    if (!py::isinstance<PyLog>(l)) return std::nullopt;
    out.push_back(*l.cast<const PyLog&>().log);
  }
  if (out.empty()) return std::nullopt;
  return out;
}

py::dict tune(const py::handle& logs, const py::handle& prior, const std::string& fixed,
              double val_fraction, std::uint64_t seed, double fa_weight, int starts,
              const py::handle& columns, const std::string& command) {
  tuning::TuneOptions o;
  std::string prior_file;
  if (py::isinstance<recognizer::Params>(prior)) {
    o.prior = prior.cast<recognizer::Params>();
  } else if (!prior.is_none()) {
    prior_file = prior.cast<fs::path>().string();
    o.prior = recognizer::load_params(prior_file);
  }
  if (!fixed.empty()) o.fixed = tuning::parse_fixed(fixed);
  o.val_fraction = val_fraction;
  o.seed = seed;
  o.fa_weight = fa_weight;
  o.starts = starts;
  o.validate();
  std::optional<std::vector<log::JointLog>> mem = logs_in_memory(logs);
  const log::ReadOptions read{.allow_nan = false, .columns = columns_of(columns)};
  std::vector<fs::path> paths;
  if (!mem) paths = paths_of(logs);
  py::dict d;
  std::string report, calibration, brief, full;
  recognizer::Params tuned;
  {
    py::gil_scoped_release release;
    const tuning::TuneData data = mem ? tuning::make_data(std::move(*mem)) : tuning::load_data(paths, read);
    const tuning::TuneSummary s = tuning::Tune(o, data);
    report = tuning::report_json(s, nullptr);
    calibration = tuning::calibration_yaml(s, data, {command, prior_file});
    brief = s.brief_report();
    full = s.full_report();
    tuned = s.tuned;
  }
  d["params"] = tuned;
  d["calibration"] = calibration;
  d["report"] = json_loads(report);
  d["brief"] = brief;
  d["full"] = full;
  return d;
}

identification::IdentifyOptions identify_options(const std::vector<std::string>& what,
                                                 double cutoff_hz, const std::string& friction_model,
                                                 const std::string& friction_side,
                                                 const std::string& parameterization,
                                                 const std::string& loss, double loss_scale) {
  namespace id = identification;
  id::IdentifyOptions o;
  o.inertial = o.friction = o.elasticity = false;
  for (const std::string& w : what) {
    if (w == "inertial") o.inertial = true;
    else if (w == "friction") o.friction = true;
    else if (w == "elasticity") o.elasticity = true;
    else throw ConfigError("identify what: '" + w + "' is not one of inertial, friction, elasticity");
  }
  auto pick = [](const std::string& field, const std::string& v, auto... choices) {
    for (const auto& [name, value] : {choices...}) {
      if (v == name) return value;
    }
    std::string known;
    for (const auto& [name, value] : {choices...}) known += (known.empty() ? "" : ", ") + std::string(name);
    throw ConfigError("identify " + field + " = '" + v + "': expected one of " + known);
  };
  using FM = id::FrictionModel;
  using FS = id::FrictionSide;
  using RL = id::RobustLoss;
  o.filter.cutoff_hz = cutoff_hz;
  o.friction_model = pick("friction_model", friction_model, std::pair{"sigmoid", FM::sigmoid},
                          std::pair{"coulomb", FM::coulomb_viscous}, std::pair{"stribeck", FM::stribeck});
  o.friction_side = pick("friction_side", friction_side, std::pair{"auto", FS::automatic},
                         std::pair{"motor", FS::motor}, std::pair{"link", FS::link});
  o.inertial_mode = pick("parameterization", parameterization,
                         std::pair{"physical", id::InertialMode::physical},
                         std::pair{"base", id::InertialMode::base});
  o.loss = pick("loss", loss, std::pair{"none", RL::none}, std::pair{"huber", RL::huber},
                std::pair{"cauchy", RL::cauchy});
  o.loss_scale = loss_scale;
  return o;
}

py::dict identify(const py::handle& logs, const fs::path& init, const std::vector<std::string>& what,
                  const py::handle& holdout, double cutoff_hz, const std::string& friction_model,
                  const std::string& friction_side, const std::string& parameterization,
                  const std::string& loss, double loss_scale, const py::handle& urdf,
                  const std::string& base_link, const std::string& tip_link,
                  const py::handle& columns) {
  const std::string init_text = read_text_file(init, "calibration file");
  identification::IdentifyOptions o = identify_options(what, cutoff_hz, friction_model,
                                                       friction_side, parameterization, loss, loss_scale);
  const std::string origin = "file '" + init.string() + "'";
  o.recognizer_a = identification::recognizer_a_of(init_text, origin);
  o.validate();
  const model::RobotModel m =
      urdf.is_none()
          ? model::RobotModel::panda().with_calibration(model::parse_calibration(init_text, origin), origin)
          : model::RobotModel::from_files(urdf.cast<fs::path>(), init, base_link, tip_link);
  const log::ReadOptions read{.allow_nan = true, .columns = columns_of(columns)};
  std::optional<std::vector<log::JointLog>> train = logs_in_memory(logs);
  std::vector<fs::path> train_paths;
  identification::CalibrationProvenance from{{}, init.string(), init_text};
  if (!train) {
    train_paths = paths_of(logs);
    for (const auto& p : train_paths) from.logs.push_back(p.string());
  } else {
    for (const auto& l : *train) from.logs.push_back(l.meta.name);
  }
  std::optional<std::vector<log::JointLog>> hold;
  std::vector<fs::path> hold_paths;
  if (!holdout.is_none()) {
    hold = logs_in_memory(holdout);
    if (!hold) hold_paths = paths_of(holdout);
  }
  std::string report, calibration, text;
  {
    py::gil_scoped_release release;
    if (!train) train = log::read_logs(train_paths, read);
    if (train->empty()) throw InputError("identify: the inputs contain no logs");
    const identification::IdentifySummary s = identification::Identify(o, m, *train);
    std::optional<identification::HoldoutReport> h;
    if (!holdout.is_none()) {
      if (!hold) hold = log::read_logs(hold_paths, read);
      h = identification::evaluate_holdout(o, m, s, *hold);
    }
    report = identification::report_json(s, h ? &*h : nullptr);
    calibration = identification::calibration_yaml(s, from);
    text = identification::report_text(s, false, h ? &*h : nullptr);
  }
  py::dict d;
  d["calibration"] = calibration;
  d["report"] = json_loads(report);
  d["text"] = text;
  return d;
}

}  // namespace

void bind_tuning(py::module_& m) {
  m.def("_tune", &tune, py::arg("logs"), py::arg("prior"), py::arg("fixed"),
        py::arg("val_fraction"), py::arg("seed"), py::arg("fa_weight"), py::arg("starts"),
        py::arg("columns"), py::arg("command"));
  m.def("_identify", &identify, py::arg("logs"), py::arg("init"), py::arg("what"),
        py::arg("holdout"), py::arg("cutoff_hz"), py::arg("friction_model"),
        py::arg("friction_side"), py::arg("parameterization"), py::arg("loss"),
        py::arg("loss_scale"), py::arg("urdf"), py::arg("base_link"), py::arg("tip_link"),
        py::arg("columns"));
}

}  // namespace dteach::python
