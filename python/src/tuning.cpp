// dteach.tune (tuning::Tune; tuning::TuneStates with per_state) and dteach.identify
// (identification::Identify), with the files the commands write: the calibration YAML and the
// JSON report (as a dict).
#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/identify_report.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/tuning/tune.hpp"
#include "dteach/tuning/tune_prior.hpp"
#include "dteach/tuning/tune_search.hpp"
#include "dteach/tuning/tune_states.hpp"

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

/// The library's defaults, read once (a TuneOptions temporary per field trips GCC 12's
/// -Wmaybe-uninitialized on its vectors).
const tuning::TuneOptions& tune_defaults() {
  static const tuning::TuneOptions d;
  return d;
}

/// dteach.tune's prior: a Params (both sets), a ParamSets, a calibration file (with per_state its
/// locked: / force_free: sections, as `dteach tune --per-state --prior`) or None (Table 2).
struct TunePrior {
  recognizer::ParamSets sets;
  std::string file;  ///< "" unless given as a file
};

TunePrior tune_prior(const py::handle& prior, bool per_state) {
  TunePrior p;
  if (py::isinstance<recognizer::ParamSets>(prior)) {
    p.sets = prior.cast<recognizer::ParamSets>();
    if (!per_state && p.sets.per_state()) {
      throw ConfigError("tune prior: per-state sets (locked and force_free differ) need "
                        "per_state=True");
    }
  } else if (py::isinstance<recognizer::Params>(prior)) {
    p.sets = recognizer::same_sets(prior.cast<recognizer::Params>());
  } else if (!prior.is_none()) {
    if (!is_path(prior)) {
      throw py::type_error("tune prior = " + repr_of(prior) +
                           ": expected a dteach.Params, a dteach.ParamSets, a calibration file or "
                           "None (Table 2)");
    }
    p.file = path_of(prior, "tune prior").string();
    p.sets = per_state ? recognizer::load_param_sets(p.file)
                       : recognizer::same_sets(recognizer::load_params(p.file));
  }
  return p;
}

/// c2_mode decay's tau_r [s] from a calibration's transmission (None: the embedded Panda's), as
/// `dteach tune --transmission`.
double transmission_tau_r(const std::optional<fs::path>& file) {
  const model::Calibration cal =
      file ? model::load_calibration(*file) : model::RobotModel::panda().calibration();
  std::vector<tuning::Transmission> joints;
  for (const model::JointCalibration& j : cal.joints) {
    joints.push_back({j.name, j.stiffness, j.damping, j.motor_inertia});
  }
  try {
    return tuning::transmission_tau_r(
        joints, file ? "'" + file->string() + "'" : std::string("the embedded Panda"));
  } catch (const ConfigError& e) {
    throw ConfigError(std::string("tune c2_mode decay: ") + e.what() + " (give tau_r)");
  }
}

/// Everything of dteach.tune but the data, converted by dteach/__init__.py (bools, ranges,
/// threads; c2_mode "" = the prior's) and checked here as `dteach tune` checks its options.
struct TuneCall {
  std::string fixed;
  double val_fraction = 0.0;
  std::uint64_t seed = 0;
  double fa_weight = 0.0;
  int starts = 0;
  std::string command;
  bool margin = true;
  bool per_state = false;
  std::string c2_mode;
  std::optional<double> tau_r;  ///< [s]; none: from the transmission
  std::optional<fs::path> transmission;
  bool tune_window = true;
  std::pair<double, double> dip_range;
  std::pair<double, double> s_range;  ///< [s]
  int threads = 0;  ///< 0: all hardware threads (the CLI's auto)
  std::string zero_offset = "none";  ///< none, start or standstill (checked by dteach/__init__.py)
  bool compare_search = false;
  std::string search = "grid";  ///< grid or random (checked by dteach/__init__.py)
  int search_levels = 0;
  int search_samples = 0;
  py::handle progress;  ///< None or callable(done, total)
};

/// The options and the prior(s) of `c` (ConfigError as the CLI's).
tuning::TuneOptions tune_options(const TuneCall& c, TunePrior& p) {
  if (c.compare_search && c.per_state) {
    throw ConfigError("tune: compare_search cannot be combined with per_state");
  }
  if (c.tau_r) Validator("tune").positive("tau_r", *c.tau_r);
  // c2_mode and tau_r apply to every prior tuned (both sets with per_state).
  std::vector<recognizer::Params*> priors{&p.sets.locked};
  if (c.per_state) priors.push_back(&p.sets.force_free);
  tuning::set_second_thresholds(priors, {c.c2_mode, c.tau_r, c.transmission.has_value()},
                                {"tau_r", "transmission", "c2_mode='decay'"},
                                [&] { return transmission_tau_r(c.transmission); });
  tuning::TuneOptions o;
  o.prior = p.sets.locked;
  if (!c.fixed.empty()) o.fixed = tuning::parse_fixed(c.fixed);
  o.val_fraction = c.val_fraction;
  o.seed = c.seed;
  o.fa_weight = c.fa_weight;
  o.starts = c.starts;
  o.threads = c.threads;
  o.margin = c.margin;
  o.tune_window = c.tune_window;
  o.dip_range = {c.dip_range.first, c.dip_range.second};
  o.s_range = {c.s_range.first, c.s_range.second};
  if (!o.tune_window &&
      (o.dip_range != tune_defaults().dip_range || o.s_range != tune_defaults().s_range)) {
    throw ConfigError("tune dip_range / s_range: only with tune_window=True (dip and s are held "
                      "with False)");
  }
  o.validate();
  return o;
}

py::dict tune(const py::handle& logs, const py::handle& prior, const py::handle& columns,
              const TuneCall& c) {
  TunePrior p = tune_prior(prior, c.per_state);
  const tuning::TuneOptions o = tune_options(c, p);
  recognizer::OffsetParams offset;
  offset.mode = recognizer::parse_zero_offset(c.zero_offset, "tune zero_offset");
  const std::string described = recognizer::describe(offset);
  const std::string offset_line = described.empty() ? described : described + "\n";
  tuning::SearchOptions so;
  so.kind = c.search == "random" ? tuning::SearchKind::random : tuning::SearchKind::grid;
  so.levels = c.search_levels;
  so.samples = c.search_samples;
  so.seed = c.seed;
  so.validate();
  const Progress progress = progress_of(c.progress, "tune");  // units: surrogate solves
  std::optional<std::vector<log::JointLog>> mem = logs_in_memory(logs);
  const log::ReadOptions read{.allow_nan = false, .columns = columns_of(columns)};
  std::vector<fs::path> paths;
  if (!mem) paths = paths_of(logs, "tune logs");
  py::dict d;
  std::string report, calibration, brief, full;
  recognizer::ParamSets tuned;
  {
    py::gil_scoped_release release;
    tuning::TuneData data = mem ? tuning::make_data(std::move(*mem)) : tuning::load_data(paths, read);
    // As `dteach tune --zero-offset`: fitted to what the recognizer will see, tau_ext corrected
    // once, the remover gated by the prior's recognizer.
    for (auto& e : data.logs) scoring::remove_offsets(e.log, o.prior, offset);
    const tuning::Provenance from{c.command, p.file};
    if (c.per_state) {
      // As `dteach tune --per-state`: both sets, the provenance of each state's pieces.
      const tuning::StatesSummary s = tuning::TuneStates(o, p.sets, data, progress);
      report = "{\"locked\": " + tuning::report_json(s.locked, nullptr) +
               ", \"force_free\": " + tuning::report_json(s.force_free, nullptr) + "}\n";
      calibration = tuning::calibration_yaml(s, data, from);
      brief = s.brief_report();
      full = s.full_report() + offset_line;
      tuned = s.tuned();
    } else {
      const tuning::TuneSummary s = tuning::Tune(o, data, progress);
      std::optional<tuning::SearchResult> search;
      if (c.compare_search) {
        search = tuning::compare_search(o, so, data, s);  // as `dteach tune --compare-search`
      }
      report = tuning::report_json(s, search ? &*search : nullptr);
      calibration = tuning::calibration_yaml(s, data, from);
      brief = s.brief_report();
      full = s.full_report() + offset_line;  // the CLI's text, in its order
      if (search) full += search->brief_report() + "\n";
      tuned = recognizer::same_sets(s.tuned);
    }
  }
  if (c.per_state) {
    d["params"] = tuned;
  } else {
    d["params"] = tuned.locked;
  }
  d["calibration"] = calibration;
  d["report"] = json_loads(report);
  d["brief"] = brief;
  d["full"] = full;
  return d;
}

/// The defaults of dteach.tune's window, margin and search arguments: the library's, as the
/// CLI's.
py::dict tune_defaults_dict() {
  const tuning::TuneOptions& o = tune_defaults();
  py::dict d;
  d["margin"] = o.margin;
  d["tune_window"] = o.tune_window;
  d["dip_range"] = py::make_tuple(o.dip_range.lo, o.dip_range.hi);
  d["s_range"] = py::make_tuple(o.s_range.lo, o.s_range.hi);
  const tuning::SearchOptions so;
  d["search_levels"] = so.levels;
  d["search_samples"] = so.samples;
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

py::dict identify(const py::handle& logs, const fs::path& init,
                  const std::vector<std::string>& what, const py::handle& holdout, double cutoff_hz,
                  const std::string& friction_model, const std::string& friction_side,
                  const std::string& parameterization, const std::string& loss, double loss_scale,
                  const py::handle& urdf, const std::string& base_link, const std::string& tip_link,
                  const py::handle& columns, const py::handle& progress_callback) {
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
    train_paths = paths_of(logs, "identify logs");
    for (const auto& p : train_paths) from.logs.push_back(p.string());
  } else {
    for (const auto& l : *train) from.logs.push_back(l.meta.name);
  }
  std::optional<std::vector<log::JointLog>> hold;
  std::vector<fs::path> hold_paths;
  if (!holdout.is_none()) {
    hold = logs_in_memory(holdout);
    if (!hold) hold_paths = paths_of(holdout, "identify holdout");
    // Refused before the fit, which may take minutes, rather than by the holdout after it.
    if (!hold && hold_paths.empty()) {
      throw InputError(
          "identify holdout: an empty list; give the held-out logs (paths or "
          "dteach.Log objects), or None for no holdout");
    }
  }
  const Progress progress = progress_of(progress_callback, "identify");  // units: Ceres solves
  std::string report, calibration, text;
  {
    py::gil_scoped_release release;
    // As `dteach identify --holdout`: a held-out path that is missing or holds no log is
    // refused before the fit.
    if (!hold_paths.empty() && log::list_logs(hold_paths).empty()) {
      throw InputError("identify holdout: " + std::to_string(hold_paths.size()) +
                       " path(s) but no log in them");
    }
    if (!train) train = log::read_logs(train_paths, read);
    if (train->empty()) throw InputError("identify: the inputs contain no logs");
    const identification::IdentifySummary s = identification::Identify(o, m, *train, progress);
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
  m.def(
      "_tune",
      [](const py::handle& logs, const py::handle& prior, const std::string& fixed,
         double val_fraction, std::uint64_t seed, double fa_weight, int starts,
         const py::handle& columns, const std::string& command, bool margin, bool per_state,
         const std::string& c2_mode, std::optional<double> tau_r,
         std::optional<fs::path> transmission, bool tune_window,
         std::pair<double, double> dip_range, std::pair<double, double> s_range, int threads,
         const std::string& zero_offset, bool compare_search, const std::string& search,
         int search_levels, int search_samples, const py::handle& progress) {
        return tune(logs, prior, columns,
                    {fixed, val_fraction, seed, fa_weight, starts, command, margin, per_state,
                     c2_mode, tau_r, std::move(transmission), tune_window, dip_range, s_range,
                     threads, zero_offset, compare_search, search, search_levels, search_samples,
                     progress});
      },
      py::arg("logs"), py::arg("prior"), py::arg("fixed"), py::arg("val_fraction"), py::arg("seed"),
      py::arg("fa_weight"), py::arg("starts"), py::arg("columns"), py::arg("command"),
      py::arg("margin"), py::arg("per_state"), py::arg("c2_mode"), py::arg("tau_r"),
      py::arg("transmission"), py::arg("tune_window"), py::arg("dip_range"), py::arg("s_range"),
      py::arg("threads"), py::arg("zero_offset"), py::arg("compare_search"), py::arg("search"),
      py::arg("search_levels"), py::arg("search_samples"), py::arg("progress"));
  m.def("_tune_defaults", &tune_defaults_dict);
  m.def("_identify", &identify, py::arg("logs"), py::arg("init"), py::arg("what"),
        py::arg("holdout"), py::arg("cutoff_hz"), py::arg("friction_model"),
        py::arg("friction_side"), py::arg("parameterization"), py::arg("loss"),
        py::arg("loss_scale"), py::arg("urdf"), py::arg("base_link"), py::arg("tip_link"),
        py::arg("columns"), py::arg("progress"));
}

}  // namespace dteach::python
