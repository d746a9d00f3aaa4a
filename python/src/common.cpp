#include "common.hpp"

#include <limits>

#include "dteach/core/error.hpp"

namespace dteach::python {

bool is_path(const py::handle& p) {
  return py::isinstance<py::str>(p) || py::hasattr(p, "__fspath__");
}

bool is_bytes(const py::handle& v) {
  return PyBytes_Check(v.ptr()) != 0 || PyByteArray_Check(v.ptr()) != 0;
}

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

namespace {

/// Why numpy's cast of dtype kind `kind` to float64 would not give the numbers meant; empty when
/// it would. Objects are left to the cast (floats, Decimals; the rest fail it).
std::string not_numbers(char kind) {
  switch (kind) {
    case 'f':
    case 'i':
    case 'u':
    case 'O':
      return {};
    case 'M':
      return "the cast would give counts of its unit, not seconds: give seconds, e.g. "
             "(t - t[0]) / np.timedelta64(1, 's')";
    case 'm':
      return "the cast would give counts of its unit, not seconds: give seconds, e.g. "
             "t / np.timedelta64(1, 's')";
    case 'c':
      return "the cast would drop the imaginary part";
    case 'b':
      return "True is not a number here";
    case 'U':
    case 'S':
      return "text";
    default:
      return "not numbers";
  }
}

}  // namespace

std::string repr_of(const py::handle& value) {
  return display_value(py::repr(value).cast<std::string>(), 80);
}

std::filesystem::path path_of(const py::handle& path, const std::string& what) {
  if (is_path(path)) {
    try {
      return path.cast<std::filesystem::path>();
    } catch (const py::cast_error&) {
      // An __fspath__ that gives neither str nor bytes: refused below like any other object.
    }
  }
  throw py::type_error(what + " = " + repr_of(path) + ": expected a path (str or os.PathLike)" +
                       (is_bytes(path) ? ", not bytes (os.fsdecode() makes one)" : ""));
}

std::vector<std::filesystem::path> paths_of(const py::handle& paths, const std::string& what) {
  if (is_path(paths)) return {path_of(paths, what)};
  // bytes is a sequence, of ints: b"x.h5" would be four paths that are not paths.
  if (is_bytes(paths) || !py::isinstance<py::sequence>(paths)) {
    throw py::type_error(what + " = " + repr_of(paths) +
                         ": expected a path (str or os.PathLike) or a sequence of them" +
                         (is_bytes(paths) ? ", not bytes (os.fsdecode() makes one)" : ""));
  }
  std::vector<std::filesystem::path> out;
  for (const py::handle& p : paths) {
    const std::string item = what + "[" + std::to_string(out.size()) + "]";
    if (py::isinstance<PyLog>(p)) {
      throw py::type_error(item + " = " + repr_of(p) +
                           ": expected a path; a list of logs is all paths or all dteach.Log "
                           "objects, not a mix");
    }
    out.push_back(path_of(p, item));
  }
  return out;
}

bool is_numpy_scalar(const py::handle& value) {
  if (py::isinstance<py::array>(value)) return py::reinterpret_borrow<py::array>(value).ndim() == 0;
  // Looked up once (step() asks per sample) and never released: a static py::object would be
  // destroyed after the interpreter.
  static PyObject* const generic =
      py::object(py::module_::import("numpy").attr("generic")).release().ptr();
  return PyObject_IsInstance(value.ptr(), generic) == 1;
}

bool is_bool(const py::handle& value) {
  if (PyBool_Check(value.ptr()) != 0) return true;
  return is_numpy_scalar(value) && py::array::ensure(value).dtype().kind() == 'b';
}

DoubleArray numbers_of(const py::handle& src, const std::string& what) {
  // What is read in place needs no look at its dtype (step() passes here per sample).
  if (DoubleArray::check_(src)) return py::reinterpret_borrow<DoubleArray>(src);
  // The dtype numpy gives the object before any cast: forcecast alone would take a datetime64
  // as its count of nanoseconds and a complex as its real part.
  const py::array raw = py::array::ensure(src);
  if (!raw) throw py::type_error(what + " = " + repr_of(src) + ": expected an array of numbers");
  const auto dtype = [&raw] { return py::str(raw.dtype()).cast<std::string>(); };
  if (const std::string why = not_numbers(raw.dtype().kind()); !why.empty()) {
    throw py::type_error(what + ": expected an array of numbers, got " + dtype() + " (" + why +
                         ")");
  }
  DoubleArray a = DoubleArray::ensure(raw);
  if (!a) {
    throw py::type_error(what + ": expected an array of numbers, got " + dtype() +
                         " items that are not numbers");
  }
  return a;
}

double number_of(const py::handle& value, const std::string& what) {
  if (PyFloat_CheckExact(value.ptr()) != 0) return PyFloat_AS_DOUBLE(value.ptr());
  const auto refuse = [&](const std::string& why) {
    throw py::type_error(what + " = " + repr_of(value) + ": expected a number" + why);
  };
  if (PyBool_Check(value.ptr()) != 0) refuse(", not a bool");
  if (py::isinstance<py::str>(value) || is_bytes(value)) refuse(", not text");
  if (py::isinstance<py::array>(value) || is_numpy_scalar(value)) {
    const py::array a = py::array::ensure(value);
    if (a.ndim() != 0) refuse(", got an array of shape " + shape_of(a));
    const char kind = a.dtype().kind();
    if (kind == 'O') return number_of(a.attr("item")(), what);
    if (kind == 'b') refuse(", not a bool");
    if (const std::string why = not_numbers(kind); !why.empty()) {
      refuse(", got " + py::str(a.dtype()).cast<std::string>() + " (" + why + ")");
    }
    return *DoubleArray::ensure(a).data();
  }
  if (PyComplex_Check(value.ptr()) != 0) refuse(" (a complex's imaginary part would be dropped)");
  if (PyLong_Check(value.ptr()) != 0) {
    const double d = PyLong_AsDouble(value.ptr());
    if (d == -1.0 && PyErr_Occurred() != nullptr) {
      PyErr_Clear();  // OverflowError: past the doubles, as a float's parse would round it
      return py::reinterpret_borrow<py::object>(value) < py::int_(0)
                 ? -std::numeric_limits<double>::infinity()
                 : std::numeric_limits<double>::infinity();
    }
    return d;
  }
  // A float, or an object that says it is one (Decimal, Fraction: __float__).
  const double d = PyFloat_AsDouble(value.ptr());
  if (d == -1.0 && PyErr_Occurred() != nullptr) {
    PyErr_Clear();
    refuse("");
  }
  return d;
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
