#include "common.hpp"

#include "dteach/core/error.hpp"

namespace dteach::python {

std::vector<std::filesystem::path> paths_of(const py::handle& paths) {
  std::vector<std::filesystem::path> out;
  if (py::isinstance<py::str>(paths) || py::hasattr(paths, "__fspath__")) {
    out.push_back(paths.cast<std::filesystem::path>());
    return out;
  }
  if (!py::isinstance<py::sequence>(paths)) {
    throw py::type_error("expected a path (str or os.PathLike) or a sequence of paths");
  }
  for (const py::handle& p : paths) out.push_back(p.cast<std::filesystem::path>());
  return out;
}

std::shared_ptr<const log::ColumnMap> columns_of(const py::handle& columns) {
  if (columns.is_none()) return nullptr;
  const std::string spec = py::str(columns).cast<std::string>();
  if (py::hasattr(columns, "__fspath__")) {
    return std::make_shared<const log::ColumnMap>(
        log::load_column_map(columns.cast<std::filesystem::path>().string()));
  }
  return std::make_shared<const log::ColumnMap>(log::load_column_map(spec));
}

recognizer::Params params_of(const py::handle& params) {
  if (params.is_none()) return {};
  if (!py::isinstance<recognizer::Params>(params)) {
    throw py::type_error("params: expected a dteach.Params (or None: the defaults), got " +
                         py::str(py::type::handle_of(params).attr("__name__")).cast<std::string>() +
                         " " + py::repr(params).cast<std::string>());
  }
  return params.cast<recognizer::Params>();
}

recognizer::ParamSets sets_of(const py::handle& params) {
  if (py::isinstance<recognizer::ParamSets>(params)) return params.cast<recognizer::ParamSets>();
  if (!params.is_none() && !py::isinstance<recognizer::Params>(params)) {
    throw py::type_error(
        "params: expected a dteach.Params or a dteach.ParamSets (or None: the defaults), got " +
        py::str(py::type::handle_of(params).attr("__name__")).cast<std::string>() + " " +
        py::repr(params).cast<std::string>());
  }
  return recognizer::same_sets(params_of(params));
}

std::shared_ptr<const model::RobotModel> model_of(const py::handle& model) {
  if (model.is_none()) return nullptr;
  if (py::isinstance<PyModel>(model)) {
    const auto& m = model.cast<const PyModel&>();
    return m.is_default ? nullptr : m.model;
  }
  // A calibration file: load it through dteach.Model.load, the one place that builds models.
  py::object loaded = py::module_::import("dteach._dteach").attr("Model").attr("load")(model);
  return loaded.cast<const PyModel&>().model;
}

Progress progress_of(const py::handle& callback, const char* function) {
  if (!callback.is_none() && PyCallable_Check(callback.ptr()) == 0) {
    throw py::type_error(
        std::string(function) + " progress: expected a callable(done, total) or None, got " +
        py::str(py::type::handle_of(callback).attr("__name__")).cast<std::string>());
  }
  // Held through a shared_ptr: copies of the Progress made without the GIL then never touch a
  // Python reference count. The binding's own copy, destroyed with the GIL held, is the last.
  auto fn = std::make_shared<py::object>(py::reinterpret_borrow<py::object>(callback));
  return [fn](std::int64_t done, std::int64_t total) {
    const py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!fn->is_none()) (*fn)(done, total);
  };
}

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(py::str(text));
}

py::array view(const double* data, py::ssize_t rows, py::ssize_t cols, const py::handle& base) {
  const auto size = static_cast<py::ssize_t>(sizeof(double));
  py::array a = cols < 0 ? py::array(py::dtype::of<double>(), {rows}, {size}, data, base)
                         : py::array(py::dtype::of<double>(), {rows, cols}, {cols * size, size},
                                     data, base);
  // The arrays are the log's own storage: writing into them would bypass the log's validation.
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

}  // namespace dteach::python
