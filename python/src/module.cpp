// The compiled part of the `dteach` Python package (`dteach._dteach`). dteach's errors become
// Python exceptions with the message unchanged: dteach.Error (a ValueError) and its subclasses
// InputError, ConfigError and IoError (also an OSError).
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string_view>

#include "common.hpp"
#include "dteach/core/error.hpp"

namespace {

/// Whether an InputError's `message` is about a file that cannot be opened: the library says the
/// file it names first ("file 'P': does not exist", "...: cannot open calibration file") is
/// missing or unopenable, and it is (a directory or another kind of file stays bad input, as does
/// an unreadable dataset inside a file that opens). The libraries call a missing file bad input,
/// the CLI's exit status for it; Python, and docs/python.md, make it an OSError, dteach.IoError.
bool unopenable_file(std::string_view message) {
  constexpr std::string_view kFile = "file '";
  if (!message.starts_with(kFile)) return false;
  // Where::str() writes "file 'P': what" or "file 'P', log 'L', ...: what".
  const std::size_t end =
      std::min(message.find("': ", kFile.size()), message.find("', ", kFile.size()));
  if (end == std::string_view::npos) return false;
  const std::string_view what = message.substr(message.find(": ", end) + 2);
  bool says_so = false;
  for (std::string_view phrase : {"does not exist", "file does not exist", "cannot open",
                                  "cannot be opened", "cannot read"}) {
    says_so = says_so || what.starts_with(phrase);
  }
  if (!says_so) return false;
  const std::filesystem::path file(message.substr(kFile.size(), end - kFile.size()));
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(file, ec);
  if (!std::filesystem::exists(st)) return true;  // also when it cannot even be looked up
  if (!std::filesystem::is_regular_file(st)) return false;
  return !std::ifstream(file, std::ios::binary);
}

}  // namespace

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
      PyErr_SetString(unopenable_file(e.what()) ? io_error.ptr() : input_error.ptr(), e.what());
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
