// The compiled part of the `dteach` Python package (`dteach._dteach`). dteach's errors become
// Python exceptions with the message unchanged: dteach.Error (a ValueError) and its subclasses
// InputError, ConfigError and IoError (also an OSError).
#include "common.hpp"
#include "dteach/core/error.hpp"

PYBIND11_MODULE(_dteach, m) {
  namespace py = pybind11;
  using namespace dteach::python;
  m.doc() = "dteach's C++ core (logs, recognizer, scoring, estimator, simulator, tuning, "
            "identification); use the `dteach` package on top of it";
  static py::exception<dteach::Error> error(m, "Error", PyExc_ValueError);
  static py::exception<dteach::InputError> input_error(m, "InputError", error.ptr());
  static py::exception<dteach::ConfigError> config_error(m, "ConfigError", error.ptr());
  // An IoError is both a dteach.Error and an OSError, so `except OSError` also catches it.
  static py::object io_error = [&] {
    py::object type_fn = py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(&PyType_Type));
    py::object t = type_fn("IoError", py::make_tuple(error, py::reinterpret_borrow<py::object>(PyExc_OSError)),
                           py::dict(py::arg("__module__") = "dteach"));
    m.attr("IoError") = t;
    return t;
  }();
  for (const char* name : {"Error", "InputError", "ConfigError"}) {
    m.attr(name).attr("__module__") = "dteach";
  }
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const dteach::InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const dteach::ConfigError& e) {
      PyErr_SetString(config_error.ptr(), e.what());
    } catch (const dteach::IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const dteach::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  m.attr("__version__") = DTEACH_VERSION;
  bind_logs(m);
  bind_recognizer(m);
  bind_param_sets(m);
  bind_scoring(m);
  bind_estimator(m);
  bind_sim(m);
  bind_tuning(m);
}
