#pragma once
/// Shared pieces of the dteach Python bindings: the one log holder every binding passes around,
/// path and column-map arguments, and numpy views. The bindings only convert: every decision is
/// made by libs/.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/core/progress.hpp"
#include "dteach/log/columns.hpp"
#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::python {

namespace py = pybind11;

/// A whole log owned by Python (`dteach.Log`); numpy arrays of its channels are views that keep
/// the Python object alive.
struct PyLog {
  std::shared_ptr<log::JointLog> log = std::make_shared<log::JointLog>();
  std::string file;  ///< where it was read from; empty for a log made in memory
};

/// A robot model (`dteach.Model`): the embedded Panda, or a calibration (+ URDF).
struct PyModel {
  std::shared_ptr<const model::RobotModel> model;
  bool is_default = true;  ///< the embedded Panda as shipped: the commands' default model
};

/// `paths`: one str / os.PathLike, or a sequence of them. TypeError naming `what` (the function
/// and argument, e.g. "read_logs paths") and the offending item otherwise.
[[nodiscard]] std::vector<std::filesystem::path> paths_of(const py::handle& paths,
                                                          const std::string& what);
/// One str / os.PathLike; TypeError naming `what` otherwise.
[[nodiscard]] std::filesystem::path path_of(const py::handle& path, const std::string& what);
/// `repr(value)`, shortened for a one-line message.
[[nodiscard]] std::string repr_of(const py::handle& value);
/// `columns`: None (dteach's own layout), a preset name or a column-map YAML file.
[[nodiscard]] std::shared_ptr<const log::ColumnMap> columns_of(const py::handle& columns);
/// None or a dteach.Params -> the Params (None: Table 2).
[[nodiscard]] recognizer::Params params_of(const py::handle& params);
/// None, a dteach.Params (both sets equal to it) or a dteach.ParamSets -> the ParamSets.
[[nodiscard]] recognizer::ParamSets sets_of(const py::handle& params);
/// None, a dteach.Model, or a calibration file name -> the model (null: the embedded Panda, as
/// the commands do without --calibration).
[[nodiscard]] std::shared_ptr<const model::RobotModel> model_of(const py::handle& model);
/// The Progress a job gets while it runs without the GIL. At every tick it takes the GIL, raises
/// a pending KeyboardInterrupt (Ctrl-C: Python only sees the signal when asked) and then calls
/// `callback(done, total)` unless it is None. Either one's exception unwinds the job and reaches
/// the caller as it was raised. TypeError when `callback` is neither None nor callable.
[[nodiscard]] Progress progress_of(const py::handle& callback, const char* function);
/// C-contiguous float64: how every binding reads an array of numbers.
using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
/// `src` as a DoubleArray: in place when it is one already, else converted once. Only real
/// numbers are converted: TypeError naming `what` for datetime64 / timedelta64 (numpy's cast
/// gives the count of its unit, e.g. ns, not seconds), complex (the cast drops the imaginary
/// part), bool, strings, and what numpy cannot make an array of numbers.
[[nodiscard]] DoubleArray numbers_of(const py::handle& src, const std::string& what);
/// One real number (a Python int or float, a numpy scalar or 0-d array of numbers, or an object
/// with __float__); TypeError naming `what` for bool, bytes, str, complex, datetime64 and
/// arrays. An int too large for a double is +-inf, for the caller's finiteness check.
[[nodiscard]] double number_of(const py::handle& value, const std::string& what);
/// Whether `value` is a Python or numpy bool (refused where a number is expected: True is not 1).
[[nodiscard]] bool is_bool(const py::handle& value);
/// A str or an os.PathLike: what the functions take as one path.
[[nodiscard]] bool is_path(const py::handle& value);
/// bytes or bytearray (refused as paths and numbers: they would convert to something not meant).
[[nodiscard]] bool is_bytes(const py::handle& value);
/// An array's shape as Python prints it: "(7,)", "(7, 1)".
[[nodiscard]] std::string shape_of(const py::array& a);
/// Whether `value` is a numpy scalar (numpy.generic) or a 0-d array.
[[nodiscard]] bool is_numpy_scalar(const py::handle& value);
/// json.loads(text).
[[nodiscard]] py::object json_loads(const std::string& text);

/// Params as a tuple of its fields (c1 as a tuple, c2_mode by name), and back: the pickled
/// state. Unvalidated both ways, so that a copy is the object as it was (attribute assignment
/// does not validate either; every use does).
[[nodiscard]] py::tuple params_state(const recognizer::Params& p);
[[nodiscard]] recognizer::Params params_from_state(const py::handle& state);

/// Read-only numpy view of `rows` x `cols` doubles (row-major) at `data`, owned by `base`;
/// a 1-D view when `cols` < 0.
[[nodiscard]] py::array view(const double* data, py::ssize_t rows, py::ssize_t cols,
                             const py::handle& base);

void bind_logs(py::module_& m);
void bind_recognizer(py::module_& m);
void bind_param_sets(py::module_& m);
void bind_scoring(py::module_& m);
void bind_estimator(py::module_& m);
void bind_sim(py::module_& m);
void bind_tuning(py::module_& m);

}  // namespace dteach::python
