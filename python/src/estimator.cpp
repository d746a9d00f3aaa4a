// dteach.Model (the robot model of estimate / simulate / identify) and dteach.estimate
// (estimator::estimate_logs, as `dteach estimate`).
#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/estimator/estimator.hpp"
#include "dteach/model/load.hpp"

namespace dteach::python {

namespace {

/// As the commands' --calibration [--urdf] [--payload] (model::load_model): the calibration's
/// source names every part (the provenance a simulated log's sim_model metadata records).
PyModel load_model(const std::filesystem::path& calibration, const py::handle& urdf,
                   const std::string& base_link, const std::string& tip_link,
                   const std::string& payload) {
  model::ModelSource source;
  source.calibration = calibration;
  if (!urdf.is_none()) source.urdf = urdf.cast<std::filesystem::path>();
  source.base_link = base_link;
  source.tip_link = tip_link;
  source.payload = payload;
  std::optional<model::RobotModel> m = model::load_model(source, "payload");
  if (!m) throw ConfigError("Model.load: calibration = '': expected a calibration YAML file");
  return {std::make_shared<const model::RobotModel>(std::move(*m)), false};
}

PyLog estimate(const PyLog& in, const py::handle& model, const std::string& method,
               const py::handle& gain, bool friction) {
  estimator::Options o;
  if (method == "static") {
    o.method = estimator::Method::static_model;
  } else if (method != "momentum") {
    throw ConfigError("estimate method = '" + method + "': expected static or momentum");
  }
  o.friction = friction;
  std::shared_ptr<const model::RobotModel> m = model_of(model);
  if (!m) m = std::make_shared<const model::RobotModel>(model::RobotModel::panda());
  if (!gain.is_none()) {
    if (o.method != estimator::Method::momentum) {
      throw ConfigError("estimate gain: applies to method momentum only");
    }
    std::vector<double> g;
    if (!is_numpy_scalar(gain) && !py::isinstance<py::str>(gain) &&
        (py::isinstance<py::sequence>(gain) || py::isinstance<py::array>(gain))) {
      const DoubleArray a = numbers_of(gain, "estimate gain");
      if (a.ndim() != 1) {
        throw ConfigError("estimate gain: expected one number or one per joint (" +
                          std::to_string(m->dof()) + ")");
      }
      g.assign(a.data(), a.data() + a.size());
    } else {
      g.assign(static_cast<std::size_t>(m->dof()), number_of(gain, "estimate gain"));
    }
    o.gain = Eigen::Map<const JointVector>(g.data(), static_cast<Eigen::Index>(g.size()));
  }
  o.validate(m->dof());
  PyLog out;
  out.file = in.file;
  std::vector<log::JointLog> logs{*in.log};
  {
    py::gil_scoped_release release;
    (void)estimator::estimate_logs(*m, o, logs);
  }
  *out.log = std::move(logs.front());
  return out;
}

}  // namespace

void bind_estimator(py::module_& m) {
  py::class_<PyModel>(m, "Model")
      .def_static("panda", [] {
        return PyModel{std::make_shared<const model::RobotModel>(model::RobotModel::panda()), true};
      })
      .def_static("load", &load_model, py::arg("calibration"), py::arg("urdf") = py::none(),
                  py::arg("base_link") = "panda_link0", py::arg("tip_link") = "panda_link8", py::arg("payload") = "")
      .def_property_readonly("dof", [](const PyModel& p) { return p.model->dof(); })
      .def_property_readonly("robot", [](const PyModel& p) { return p.model->calibration().robot; })
      .def_property_readonly("source", [](const PyModel& p) { return p.model->calibration().source; })
      .def_property_readonly("link_names", [](const PyModel& p) { return p.model->link_names(); })
      .def("to_yaml", [](const PyModel& p) { return model::to_yaml(p.model->calibration()); })
      .def("__repr__", [](const PyModel& p) {
        return "dteach.Model(" + p.model->calibration().robot + ", " +
               std::to_string(p.model->dof()) + " joints: " + p.model->calibration().source + ")";
      });
  m.def("estimate", &estimate, py::arg("log"), py::arg("model") = py::none(),
        py::arg("method") = "momentum", py::arg("gain") = py::none(), py::arg("friction") = true,
        "The log with tau_ext estimated from q, dq, tau_J (a motor log is returned unchanged).");
}

}  // namespace dteach::python
