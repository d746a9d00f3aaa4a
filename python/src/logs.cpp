// dteach.Log, read_log / read_logs / list_logs, write_log, column maps and sanity checks
// (libs/log). A Log owns a log::JointLog; its channels are read-only numpy views of it.
#include <algorithm>
#include <cstdint>
#include <optional>

#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/log/sanity.hpp"

namespace dteach::python {

namespace {

namespace fs = std::filesystem;
using log::Index;

/// Copies a (rows, dof) array into a channel; ConfigError naming the argument otherwise.
void fill_channel(SampleMatrix& dst, const py::handle& src, const char* name, Index rows, int& dof) {
  const DoubleArray a = numbers_of(src, std::string("Log ") + name);
  if (a.ndim() != 2 || a.shape(0) != rows || (dof > 0 && a.shape(1) != dof)) {
    throw ConfigError(std::string("Log ") + name + " = array of shape " + shape_of(a) +
                      ": expected (" + std::to_string(rows) + ", " +
                      (dof > 0 ? std::to_string(dof) : std::string("dof")) +
                      "), one row per sample of t");
  }
  dof = static_cast<int>(a.shape(1));
  dst = Eigen::Map<const SampleMatrix>(a.data(), rows, dof);
}

log::Metadata metadata_of(const py::dict& meta, int dof) {
  log::Metadata m;
  m.dof = dof;
  for (const auto& [k, v] : meta) {
    const std::string key = py::str(k).cast<std::string>();
    if (key == "name") {
      m.name = py::str(v).cast<std::string>();
    } else if (key == "robot") {
      m.robot = py::str(v).cast<std::string>();
    } else if (key == "source") {
      m.source = py::str(v).cast<std::string>();
    } else if (key == "nominal_rate_hz") {
      // The readers' rule (CSV header, HDF5 attribute) and the writers': a Log that breaks it
      // would be recognized and scored, then refused by write_log.
      m.nominal_rate_hz = number_of(v, "Log meta nominal_rate_hz");
      if (!std::isfinite(m.nominal_rate_hz) || m.nominal_rate_hz < 0.0) {
        throw ConfigError("Log meta nominal_rate_hz = " + format_shortest(m.nominal_rate_hz) +
                          ": expected a finite rate >= 0 Hz (0 = unknown)");
      }
    } else if (key == "dof" || key == "schema_version") {
      // Facts of the data and of the format, not settings: checked against them.
      const int expected = key == "dof" ? dof : log::kSchemaVersion;
      if (number_of(v, "Log meta " + key) != expected) {
        throw ConfigError("Log meta " + key + " = " + py::str(v).cast<std::string>() +
                          ": expected " + std::to_string(expected));
      }
    } else if (key.empty()) {
      throw ConfigError("Log meta: a key is empty; expected a name (no file format has a key '')");
    } else {
      m.extra[key] = py::str(v).cast<std::string>();
    }
  }
  return m;
}

log::LabelKind label_kind_of(const py::handle& kind) {
  if (py::isinstance<py::str>(kind)) {
    const std::string name = kind.cast<std::string>();
    if (auto k = log::parse_label_kind(name)) return *k;
    throw ConfigError("Log label kind = '" + name + "': not a label kind (double_tap, single_tap, "
                      "pseudo_double_tap, push, collision, teaching, release, noise)");
  }
  const double code = number_of(kind, "Log label kind");
  if (!(code == std::floor(code)) || !log::is_label_kind_code(static_cast<std::int64_t>(code))) {
    throw ConfigError("Log label kind = " + format_shortest(code) + ": not a label kind code (0.." +
                      std::to_string(log::kLabelKindCount - 1) + ")");
  }
  return static_cast<log::LabelKind>(static_cast<int>(code));
}

/// State codes read exactly: numpy's cast to int32 would make 2**32 + 1 and 1.7 both 1. Each
/// kind is read as its widest type, which holds every value of the kind.
Eigen::VectorXi state_codes(const py::handle& state, Index rows) {
  const py::array raw = py::array::ensure(state);
  const char kind = raw ? raw.dtype().kind() : 'O';
  if (kind != 'i' && kind != 'u' && kind != 'f') {
    throw py::type_error(
        "Log state: expected BehaviorState codes (integers) or names, got " +
        (raw ? "an array of " + py::str(raw.dtype()).cast<std::string>() : repr_of(state)));
  }
  if (raw.ndim() != 1 || raw.shape(0) != rows) {
    throw ConfigError("Log state: expected a 1-D array of " + std::to_string(rows) +
                      " BehaviorState codes");
  }
  const auto refuse = [](Index i, const std::string& value, const std::string& why) {
    throw ConfigError("Log state[" + std::to_string(i) + "] = " + value + ": " + why +
                      "; expected a BehaviorState code 0.." +
                      std::to_string(log::kBehaviorStateCount - 1) + " (dteach.STATE_NAMES)");
  };
  constexpr int kCount = log::kBehaviorStateCount;
  Eigen::VectorXi out(rows);
  if (kind == 'f') {
    const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
    for (Index i = 0; i < rows; ++i) {
      const double v = a.data()[i];
      if (!(v == std::floor(v))) refuse(i, format_shortest(v), "not a whole number");
      if (!(v >= 0 && v < kCount)) refuse(i, format_shortest(v), "out of range");
      out[i] = static_cast<int>(v);
    }
  } else if (kind == 'u') {
    const auto a =
        py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
    for (Index i = 0; i < rows; ++i) {
      const std::uint64_t v = a.data()[i];
      if (v >= kCount) refuse(i, std::to_string(v), "out of range");
      out[i] = static_cast<int>(v);
    }
  } else {
    const auto a =
        py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>::ensure(raw);
    for (Index i = 0; i < rows; ++i) {
      const std::int64_t v = a.data()[i];
      if (v < 0 || v >= kCount) refuse(i, std::to_string(v), "out of range");
      out[i] = static_cast<int>(v);
    }
  }
  return out;
}

log::Label label_of(const py::handle& l, std::size_t index) {
  const std::string at = "Log labels[" + std::to_string(index) + "]";
  if (py::isinstance<py::str>(l) || !py::isinstance<py::sequence>(l) || py::len(l) != 4) {
    throw ConfigError(at + " = " + repr_of(l) + ": expected (kind, t_start, t_end, joint)");
  }
  const auto item = l.cast<py::sequence>();
  const double joint = number_of(item[3], at + " joint");
  if (!(joint == std::floor(joint)) || !(std::abs(joint) < 1e9)) {
    throw ConfigError(at + " joint = " + format_shortest(joint) +
                      ": expected a joint number (1-based; 0: none)");
  }
  return {label_kind_of(item[0]), number_of(item[1], at + " t_start"),
          number_of(item[2], at + " t_end"), static_cast<int>(joint)};
}

PyLog make_log(const py::handle& t, const py::handle& q, const py::handle& dq,
               const py::handle& tau_J, const py::handle& tau_ext, const py::handle& tau_ext_true,
               const py::handle& state, const py::handle& labels, const py::dict& meta,
               bool allow_nan) {
  PyLog out;
  log::JointLog& lg = *out.log;
  const DoubleArray ta = numbers_of(t, "Log t");
  if (ta.ndim() != 1) throw ConfigError("Log t: expected a 1-D array of times [s]");
  const Index rows = ta.shape(0);
  lg.samples.t = Eigen::Map<const Eigen::VectorXd>(ta.data(), rows);
  int dof = 0;
  const std::pair<log::Channel, py::handle> given[] = {
      {log::Channel::q, q},           {log::Channel::dq, dq},
      {log::Channel::tau_J, tau_J},   {log::Channel::tau_ext, tau_ext},
      {log::Channel::tau_ext_true, tau_ext_true}};
  for (const auto& [c, a] : given) {
    const bool present = !a.is_none();
    lg.layout.set_channel(c, present);
    if (present) fill_channel(lg.samples[c], a, std::string(log::channel_name(c)).c_str(), rows, dof);
  }
  lg.layout.dof = dof;
  if (!state.is_none()) {
    lg.samples.state = state_codes(state, rows);
    lg.layout.has_state = true;
  }
  lg.meta = metadata_of(meta, dof);
  if (lg.meta.name.empty()) lg.meta.name = "log";
  if (!labels.is_none()) {
    for (const py::handle& l : labels) lg.labels.push_back(label_of(l, lg.labels.size()));
  }
  const Where where{"", lg.meta.name, -1, ""};
  log::validate_layout(lg.layout, lg.meta, where);
  log::validate(lg, {.allow_nan = allow_nan}, where);
  return out;
}

py::dict meta_dict(const log::Metadata& m) {
  py::dict d;
  d["name"] = m.name;
  d["robot"] = m.robot;
  d["dof"] = m.dof;
  d["nominal_rate_hz"] = m.nominal_rate_hz;
  d["source"] = m.source;
  d["schema_version"] = m.schema_version;
  for (const auto& [k, v] : m.extra) d[py::str(k)] = v;
  return d;
}

py::object channel(const py::object& self, log::Channel c) {
  const PyLog& l = self.cast<const PyLog&>();
  if (!l.log->layout.has_channel(c)) return py::none();
  const SampleMatrix& x = l.log->samples[c];
  return view(x.data(), x.rows(), x.cols(), self);
}

std::vector<PyLog> read_all(const py::handle& paths, const py::handle& columns, bool allow_nan,
                            const std::string& only) {
  const log::ReadOptions read{.allow_nan = allow_nan, .columns = columns_of(columns)};
  const std::vector<fs::path> p = paths_of(paths, "read_logs paths");
  std::vector<PyLog> out;
  py::gil_scoped_release release;
  for (const log::LogRef& ref : log::list_logs(p)) {
    if (!only.empty() && ref.log != only) continue;
    PyLog l;
    *l.log = log::read_log(ref, read);
    l.file = ref.file.string();
    out.push_back(std::move(l));
  }
  return out;
}

/// "file 'a.h5'", "directory 'd'", or several of them.
std::string describe(const std::vector<fs::path>& paths) {
  std::string out;
  for (const fs::path& p : paths) {
    std::error_code ec;
    out += (out.empty() ? "" : ", ") +
           std::string(fs::is_directory(p, ec) ? "directory '" : "file '") + p.string() + "'";
  }
  return out;
}

/// "N logs (a, b, ...)" with at most a few names: a dataset may hold thousands.
std::string some_names(const std::vector<const log::LogRef*>& refs) {
  constexpr std::size_t kShown = 10;
  std::string names;
  for (std::size_t i = 0; i < refs.size() && i < kShown; ++i) {
    names += (i ? ", " : "") + refs[i]->log;
  }
  if (refs.size() > kShown) names += ", ... (" + std::to_string(refs.size() - kShown) + " more)";
  return std::to_string(refs.size()) + (refs.size() == 1 ? " log (" : " logs (") + names + ")";
}

PyLog read_one(const py::handle& path, const py::handle& columns, bool allow_nan,
               const std::string& name) {
  const log::ReadOptions read{.allow_nan = allow_nan, .columns = columns_of(columns)};
  const std::vector<fs::path> p = paths_of(path, "read_log path");
  if (p.empty()) {
    throw InputError(
        "read_log path: an empty sequence; expected a log file (str or os.PathLike), "
        "or a list of files and directories holding one log");
  }
  std::vector<log::LogRef> refs;
  {
    py::gil_scoped_release release;
    for (log::LogRef& ref : log::list_logs(p)) {
      if (name.empty() || ref.log == name) refs.push_back(std::move(ref));
    }
  }
  if (refs.empty()) {
    throw InputError(
        describe(p) + ": " +
        (name.empty() ? std::string("contains no logs") : "no log named '" + name + "'"));
  }
  if (refs.size() > 1) {
    // Grouped by the file that holds them: the paths may be several files and directories.
    std::vector<std::pair<fs::path, std::vector<const log::LogRef*>>> files;
    for (const log::LogRef& r : refs) {
      if (files.empty() || files.back().first != r.file) files.push_back({r.file, {}});
      files.back().second.push_back(&r);
    }
    const std::string hint = "; name one with log=NAME, or use read_logs()";
    if (files.size() == 1) {
      throw InputError("file '" + files.front().first.string() + "': holds " +
                       some_names(files.front().second) + hint);
    }
    std::string each;
    for (const auto& [file, in] : files) {
      each += (each.empty() ? "" : "; ") + ("file '" + file.string() + "': " + some_names(in));
    }
    throw InputError("read_log: the paths hold " + std::to_string(refs.size()) +
                     " logs in total (" + each + ")" + hint);
  }
  PyLog out;
  {
    py::gil_scoped_release release;
    *out.log = log::read_log(refs.front(), read);
  }
  out.file = refs.front().file.string();
  return out;
}

void write(const py::handle& logs, const py::handle& path) {
  const fs::path target = path_of(path, "write_log path");
  std::vector<log::JointLog> all;
  if (py::isinstance<PyLog>(logs)) {
    all.push_back(*logs.cast<const PyLog&>().log);
  } else {
    const std::string expected = ": expected a dteach.Log or a list of them";
    if (is_path(logs) || !py::isinstance<py::sequence>(logs)) {
      throw py::type_error(
          "write_log log = " + repr_of(logs) + expected +
          (is_path(logs) ? " (read_log() reads a file; dteach convert copies one)" : ""));
    }
    for (const py::handle& l : logs) {
      if (!py::isinstance<PyLog>(l)) {
        throw py::type_error("write_log log[" + std::to_string(all.size()) + "] = " + repr_of(l) +
                             expected);
      }
      all.push_back(*l.cast<const PyLog&>().log);
    }
  }
  const std::string e = lower_extension(target);
  if (e == ".csv" && all.size() != 1) {
    throw ConfigError("write_log '" + target.string() + "': a CSV file holds one log, got " +
                      std::to_string(all.size()) + "; write an HDF5 file (.h5) instead");
  }
  if (e != ".csv" && e != ".h5" && e != ".hdf5") {
    throw ConfigError("write_log '" + target.string() +
                      "': name an HDF5 file (.h5, .hdf5) or a CSV file (.csv)");
  }
  py::gil_scoped_release release;
  try {
    if (e == ".csv") {
      log::write_csv(target, all.front());
    } else {
      log::write_hdf5(target, all);
    }
  } catch (const InputError&) {
    throw;
  } catch (const ConfigError&) {
    throw;
  } catch (const IoError&) {
    throw;
  } catch (const Error& err) {
    // The HDF5 writer's own refusals (a log's name or metadata, a name given twice) are plain
    // dteach::Error, the CSV writer's like them InputError: both are about the logs given.
    throw InputError(err.what());
  }
}

log::RobotLimits limits_of(const model::RobotModel& m) {
  log::RobotLimits l;
  l.robot = m.calibration().robot;
  for (const model::JointCalibration& j : m.calibration().joints) {
    l.q_min.push_back(j.q_min);
    l.q_max.push_back(j.q_max);
    l.dq_max.push_back(j.dq_max);
    l.tau_max.push_back(j.tau_max);
  }
  return l;
}

/// The commands' checks (tools/dteach check_logs): a given model's limits, else the Panda's for a
/// log that says it is a Panda's, else the model-free checks.
py::list sanity(const py::handle& paths, const py::handle& columns, const py::handle& model) {
  const log::ReadOptions read{.allow_nan = false, .columns = columns_of(columns)};
  const std::shared_ptr<const model::RobotModel> m = model_of(model);
  const std::vector<fs::path> p = paths_of(paths, "check_sanity paths");
  std::vector<std::pair<bool, std::string>> found;
  {
    py::gil_scoped_release release;
    std::optional<log::RobotLimits> given, panda;
    if (m) {
      given = limits_of(*m);
    } else if (!model.is_none()) {
      given = limits_of(model::RobotModel::panda());
    }
    for (const log::LogRef& ref : log::list_logs(p)) {
      const log::RobotLimits* limits = given ? &*given : nullptr;
      if (!limits && log::open_log(ref, read)->header().meta.robot == "panda") {
        if (!panda) panda = limits_of(model::RobotModel::panda());
        limits = &*panda;
      }
      for (const log::SanityFinding& f : log::check_log_sanity(ref, read, limits)) {
        found.emplace_back(f.severity == log::Severity::error, f.message);
      }
    }
  }
  py::list out;
  for (const auto& [error, message] : found) {
    out.append(py::make_tuple(error ? "error" : "warning", message));
  }
  return out;
}

}  // namespace

void bind_logs(py::module_& m) {
  py::class_<PyLog>(m, "Log", py::dynamic_attr())
      .def(py::init(&make_log), py::arg("t"), py::arg("q"), py::arg("dq"),
           py::arg("tau_J") = py::none(), py::arg("tau_ext") = py::none(),
           py::arg("tau_ext_true") = py::none(), py::arg("state") = py::none(),
           py::arg("labels") = py::none(), py::arg("meta") = py::dict(),
           py::arg("allow_nan") = false)
      .def_property_readonly("t", [](const py::object& self) {
        const PyLog& l = self.cast<const PyLog&>();
        return view(l.log->samples.t.data(), l.log->samples.t.size(), -1, self);
      })
      .def_property_readonly("q", [](const py::object& s) { return channel(s, log::Channel::q); })
      .def_property_readonly("dq", [](const py::object& s) { return channel(s, log::Channel::dq); })
      .def_property_readonly("tau_J", [](const py::object& s) { return channel(s, log::Channel::tau_J); })
      .def_property_readonly("tau_ext", [](const py::object& s) { return channel(s, log::Channel::tau_ext); })
      .def_property_readonly("tau_ext_true",
                             [](const py::object& s) { return channel(s, log::Channel::tau_ext_true); })
      .def_property_readonly("state_codes", [](const py::object& self) -> py::object {
        const PyLog& l = self.cast<const PyLog&>();
        if (!l.log->layout.has_state) return py::none();
        const Eigen::VectorXi& s = l.log->samples.state;
        py::array a(py::dtype::of<std::int32_t>(), {s.size()}, {py::ssize_t{sizeof(int)}}, s.data(), self);
        py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
        return a;
      })
      .def_property_readonly("meta", [](const PyLog& l) { return meta_dict(l.log->meta); })
      .def_property_readonly("label_tuples", [](const PyLog& l) {
        py::list out;
        for (const log::Label& x : l.log->labels) {
          out.append(py::make_tuple(std::string(log::to_string(x.kind)), x.t_start, x.t_end, x.joint));
        }
        return out;
      })
      .def_property_readonly("file", [](const PyLog& l) { return l.file; })
      .def_property_readonly("name", [](const PyLog& l) { return l.log->meta.name; })
      .def_property_readonly("dof", [](const PyLog& l) { return l.log->dof(); })
      .def("__len__", [](const PyLog& l) { return l.log->size(); });

  m.def("read_log", &read_one, py::arg("path"), py::arg("columns") = py::none(),
        py::arg("allow_nan") = false, py::arg("log") = "");
  m.def("read_logs", &read_all, py::arg("paths"), py::arg("columns") = py::none(),
        py::arg("allow_nan") = false, py::arg("log") = "");
  m.def("list_logs", [](const py::handle& paths) {
    py::list out;
    for (const log::LogRef& r : log::list_logs(paths_of(paths, "list_logs paths"))) {
      out.append(py::make_tuple(r.file.string(), r.log));
    }
    return out;
  }, py::arg("paths"));
  m.def("write_log", &write, py::arg("log"), py::arg("path"));
  m.def("check_sanity", &sanity, py::arg("paths"), py::arg("columns") = py::none(),
        py::arg("model") = py::none());
  m.def("column_presets", [] {
    std::vector<std::string> out;
    for (std::string_view p : log::column_presets()) out.emplace_back(p);
    return out;
  });
  m.def("column_preset_text", [](const std::string& name) {
    const std::string_view t = log::column_preset_text(name);
    if (t.empty()) throw ConfigError("column preset '" + name + "': unknown");
    return std::string(t);
  });
  m.attr("STATE_NAMES") = [] {
    py::tuple t(log::kBehaviorStateCount);
    for (int i = 0; i < log::kBehaviorStateCount; ++i) {
      t[i] = std::string(log::to_string(static_cast<log::BehaviorState>(i)));
    }
    return t;
  }();
  m.attr("LABEL_KINDS") = [] {
    py::tuple t(log::kLabelKindCount);
    for (int i = 0; i < log::kLabelKindCount; ++i) {
      t[i] = std::string(log::to_string(static_cast<log::LabelKind>(i)));
    }
    return t;
  }();
}

}  // namespace dteach::python
