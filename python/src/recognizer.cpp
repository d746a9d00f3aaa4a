// dteach.Params, recognize() over numpy arrays or a Log, and the streaming Recognizer
// (libs/recognizer; a Log goes through scoring::recognize_by_state, as `dteach recognize` does).
#include <pybind11/operators.h>

#include <array>
#include <cstdint>
#include <mutex>

#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/scoring/recognize.hpp"
#include "dteach/scoring/recognize_sets.hpp"

namespace dteach::python {

namespace {

using recognizer::Event;
using recognizer::Params;
using Array = DoubleArray;

/// The data addresses recognize() last read, for the zero-copy test (`_last_input_addresses`).
std::array<std::uintptr_t, 3> g_last_inputs{};

/// Events as columns (numpy arrays) in Event's field order; dteach/__init__.py makes them one
/// structured array with the reason as a string.
py::dict event_columns(const std::vector<Event>& ev) {
  const auto n = static_cast<py::ssize_t>(ev.size());
  py::array_t<bool> recognized(n);
  py::array_t<std::uint8_t> reason(n);
  py::array_t<std::int32_t> joint(n);
  constexpr int kNumbers = 12;
  std::array<py::array_t<double>, kNumbers> num;
  for (auto& a : num) a = py::array_t<double>(n);
  for (py::ssize_t i = 0; i < n; ++i) {
    const Event& e = ev[static_cast<std::size_t>(i)];
    recognized.mutable_at(i) = e.recognized;
    reason.mutable_at(i) = static_cast<std::uint8_t>(e.reason);
    joint.mutable_at(i) = e.joint;
    const double v[kNumbers] = {e.t_start, e.t_p1, e.p1,  e.ratio,     e.c2,    e.t_p2,
                                e.p2,      e.t_v,  e.t_decided, e.int_v, e.int_f, 0.0};
    for (int k = 0; k < kNumbers - 1; ++k) num[k].mutable_at(i) = v[k];
  }
  py::dict d;
  d["recognized"] = recognized;
  d["reason"] = reason;
  d["joint"] = joint;
  const char* names[] = {"t_start", "t_p1", "p1", "ratio", "c2", "t_p2",
                         "p2", "t_v", "t_decided", "int_v", "int_f"};
  for (int k = 0; k < kNumbers - 1; ++k) d[names[k]] = num[k];
  return d;
}

py::tuple event_tuple(const Event& e) {
  return py::make_tuple(e.recognized, std::string(recognizer::to_string(e.reason)), e.joint,
                        e.t_start, e.t_p1, e.p1, e.ratio, e.c2, e.t_p2, e.p2, e.t_v, e.t_decided,
                        e.int_v, e.int_f);
}

/// (n,) times and two (n, dof) arrays; InputError naming `function` and the argument otherwise.
int check_shapes(const Array& t, const Array& dq, const Array& tau, const std::string& function) {
  if (t.ndim() != 1) throw InputError(function + ": t must be 1-D (one time per sample) [s]");
  const py::ssize_t n = t.shape(0);
  for (const auto& [a, name] : {std::pair{&dq, "dq"}, std::pair{&tau, "tau_ext"}}) {
    if (a->ndim() != 2 || a->shape(0) != n) {
      throw InputError(function + ": " + name + " must have shape (" + std::to_string(n) +
                       ", dof), one row per sample of t");
    }
  }
  if (dq.shape(1) != tau.shape(1)) {
    throw InputError(function + ": dq has " + std::to_string(dq.shape(1)) + " joints, tau_ext " +
                     std::to_string(tau.shape(1)));
  }
  return static_cast<int>(dq.shape(1));
}

/// Rows [0, n) through `r` by its block path (the events step() would give, row for row);
/// called without the GIL.
void run(recognizer::Recognizer& r, const double* t, const double* dq, const double* tau,
         py::ssize_t n, std::vector<Event>& out) {
  const auto rows = static_cast<std::size_t>(n);
  const auto values = rows * static_cast<std::size_t>(r.dof());
  r.step_block({std::span<const double>(t, rows), std::span<const double>(dq, values),
                std::span<const double>(tau, values)},
               out);
}

/// The first input the readers refuse (log::SampleValidator's rules: times finite and strictly
/// increasing; no NaN/Inf in dq or tau_ext unless allow_nan), as a one-line message naming the
/// array and its index; empty when there is none. Only looked for when the recognizer skipped a
/// row, which every such input makes it do: a clean input costs nothing.
std::string first_refused(const Array& t, const Array& dq, const Array& tau, bool allow_nan) {
  const auto n = static_cast<std::size_t>(t.shape(0));
  const auto dof = static_cast<std::size_t>(dq.shape(1));
  const double* T = t.data();
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(T[i])) {
      return "recognize: t[" + std::to_string(i) + "] = " + format_shortest(T[i]) +
             ": timestamps must be finite";
    }
    if (i > 0 && !(T[i] > T[i - 1])) {
      return "recognize: t[" + std::to_string(i) + "] = " + format_shortest(T[i]) +
             " s is not after t[" + std::to_string(i - 1) + "] = " + format_shortest(T[i - 1]) +
             " s; timestamps must be strictly increasing";
    }
  }
  if (allow_nan) return {};
  for (const auto& [a, name] : {std::pair{&dq, "dq"}, std::pair{&tau, "tau_ext"}}) {
    const double* x = a->data();
    for (std::size_t q = 0; q < n * dof; ++q) {
      if (!std::isfinite(x[q])) {
        return std::string("recognize: ") + name + "[" + std::to_string(q / dof) + ", " +
               std::to_string(q % dof) + "] = " + format_shortest(x[q]) +
               " (NaN/Inf refused; pass allow_nan=True to skip such samples, as --allow-nan)";
      }
    }
  }
  return {};
}

py::dict recognize_arrays(const py::handle& t_in, const py::handle& dq_in, const py::handle& tau_in,
                          const py::handle& params, double min_dt_hint, bool allow_nan) {
  const Array t = numbers_of(t_in, "recognize t");
  const Array dq = numbers_of(dq_in, "recognize dq");
  const Array tau = numbers_of(tau_in, "recognize tau_ext");
  const int dof = check_shapes(t, dq, tau, "recognize");
  const Params p = params_of(params);
  g_last_inputs = {reinterpret_cast<std::uintptr_t>(t.data()),
                   reinterpret_cast<std::uintptr_t>(dq.data()),
                   reinterpret_cast<std::uintptr_t>(tau.data())};
  std::vector<Event> events;
  std::uint64_t skipped = 0;
  {
    py::gil_scoped_release release;
    recognizer::Recognizer r(p, dof, min_dt_hint);
    run(r, t.data(), dq.data(), tau.data(), t.shape(0), events);
    skipped = r.state().skipped;
  }
  if (skipped > 0) {
    if (const std::string why = first_refused(t, dq, tau, allow_nan); !why.empty())
      throw InputError(why);
  }
  return event_columns(events);
}

/// `params`: None, a Params or a ParamSets (each candidate from the set of the state it began in,
/// when the log has a state channel).
py::dict recognize_log(const PyLog& l, const py::handle& params) {
  const recognizer::ParamSets sets = sets_of(params);
  scoring::StateRun run;
  {
    py::gil_scoped_release release;
    run = scoring::recognize_by_state(*l.log, sets);
  }
  py::dict d = event_columns(run.result.events);
  d["_samples"] = run.result.samples;
  d["_skipped"] = run.result.skipped;
  d["_per_state"] = run.per_state;
  return d;
}

/// Applies `key = value` through recognizer::set_param, so keys and values are checked (and
/// refused with the library's messages) exactly as `--set key=value` is. Numbers are passed in
/// shortest round-trip form: bit-exact.
void set_one(Params& p, const std::string& key, const py::handle& value) {
  const std::string at = "Params " + key;
  const std::string expected = key == "c1" ? "a sequence of numbers" : "a number";
  const std::string or_text = " (or its text, as --set takes it)";
  // Both would convert without a word to something not meant: b'12' is the numbers 49 and 50
  // (b'0.9' those of its bytes), True is 1.
  if (is_bool(value) || is_bytes(value)) {
    throw py::type_error(at + " = " + repr_of(value) + ": expected " + expected + ", not " +
                         (is_bool(value) ? "a bool" : "bytes") + or_text);
  }
  std::string text;
  if (py::isinstance<py::str>(value)) {
    text = value.cast<std::string>();
  } else if (key == "c2_mode") {
    throw py::type_error(at + " = " + repr_of(value) + ": expected 'constant' or 'decay'");
  } else if (key == "c1" && !is_numpy_scalar(value) &&
             (py::isinstance<py::sequence>(value) || py::isinstance<py::array>(value))) {
    std::size_t i = 0;
    for (const py::handle& v : value) {
      try {
        text +=
            (text.empty() ? "" : ",") + format_shortest(number_of(v, "item " + std::to_string(i)));
      } catch (const py::type_error& e) {
        throw py::type_error(at + " = " + repr_of(value) + ": expected a sequence of numbers (" +
                             e.what() + ")");
      }
      ++i;
    }
  } else {
    text = format_shortest(number_of(value, at));
  }
  recognizer::set_param(p, key, text);
}

/// Params(**kw): as `--set` each value is checked when it is set, then the whole set (validate())
/// before use; here before the object exists, so that an invalid one is not made.
Params make_params(const py::kwargs& kw) {
  Params p;
  for (const auto& [k, v] : kw) set_one(p, k.cast<std::string>(), v);
  p.validate();
  return p;
}

/// The decay keys, when to_yaml() writes them too (a non-default value or mode).
std::string decay_repr(const Params& p) {
  const Params defaults;
  if (p.c2_mode == defaults.c2_mode && p.a_min == defaults.a_min && p.tau_r == defaults.tau_r) {
    return {};
  }
  return ", c2_mode='" + std::string(recognizer::to_string(p.c2_mode)) +
         "', a_min=" + format_shortest(p.a_min) + ", tau_r=" + format_shortest(p.tau_r);
}

std::string repr(const Params& p) {
  std::string c1;
  for (double v : p.c1) c1 += (c1.empty() ? "" : ", ") + format_shortest(v);
  return "dteach.Params(c1=[" + c1 + "], a=" + format_shortest(p.a) + ", t1=" +
         format_shortest(p.t1) + ", t2=" + format_shortest(p.t2) + ", s=" + format_shortest(p.s) +
         ", e_v=" + format_shortest(p.e_v) + ", e_f=" + format_shortest(p.e_f) + ", dip=" +
         format_shortest(p.dip) + decay_repr(p) + ")";
}

/// The streaming recognizer for live use: one sample per step(). One object may be shared by
/// threads: feed() runs without the GIL, so every call takes `mutex` to keep the calls whole.
struct PyRecognizer {
  explicit PyRecognizer(recognizer::Recognizer rec) : r(std::move(rec)) {}
  recognizer::Recognizer r;
  std::mutex mutex;
};

/// Locks `self` for a call that keeps the GIL. The holder may be a feed() about to take the GIL
/// back, so this thread lets the GIL go while it waits (never holds the GIL waiting for the
/// mutex); uncontended, it keeps the GIL, and a step() costs no GIL switch.
std::unique_lock<std::mutex> lock_with_gil(PyRecognizer& self) {
  std::unique_lock<std::mutex> lock(self.mutex, std::try_to_lock);
  if (!lock.owns_lock()) {
    const py::gil_scoped_release release;
    lock.lock();
  }
  return lock;
}

}  // namespace

py::tuple params_state(const Params& p) {
  return py::make_tuple(py::tuple(py::cast(p.c1)), p.a, p.t1, p.t2, p.s, p.e_v, p.e_f, p.dip,
                        std::string(recognizer::to_string(p.c2_mode)), p.a_min, p.tau_r);
}

Params params_from_state(const py::handle& state) {
  // Pickles made before the tuple state hold the YAML text (validated, as they always were).
  if (py::isinstance<py::str>(state))
    return recognizer::parse_params(state.cast<std::string>(), "<pickle>");
  const auto t = state.cast<py::tuple>();
  if (t.size() != 11)
    throw py::type_error("Params pickle: expected 11 fields, got " + std::to_string(t.size()));
  Params p;
  p.c1 = t[0].cast<std::vector<double>>();
  double* fields[] = {&p.a, &p.t1, &p.t2, &p.s, &p.e_v, &p.e_f, &p.dip};
  for (std::size_t i = 0; i < std::size(fields); ++i) *fields[i] = t[i + 1].cast<double>();
  recognizer::set_param(p, "c2_mode", t[8].cast<std::string>());
  p.a_min = t[9].cast<double>();
  p.tau_r = t[10].cast<double>();
  return p;
}

void bind_recognizer(py::module_& m) {
  py::class_<Params> params(m, "Params");
  params.def(py::init(&make_params))
      .def_static("load", &recognizer::load_params, py::arg("path"))
      .def_static("from_yaml", &recognizer::parse_params, py::arg("text"),
                  py::arg("origin") = "<string>")
      .def(
          "set",
          [](Params& p, const py::args& assignments, const py::kwargs& kw) -> Params& {
            // All or nothing, validated as Params(**kw): a refused call leaves `p` as it was.
            Params next = p;
            for (const py::handle& a : assignments) {
              if (!py::isinstance<py::str>(a)) {
                throw py::type_error("Params.set: " + repr_of(a) +
                                     ": expected 'key=value' text (or key=value keywords)");
              }
              recognizer::set_param(next, a.cast<std::string>());
            }
            for (const auto& [k, v] : kw) set_one(next, k.cast<std::string>(), v);
            next.validate();
            p = std::move(next);
            return p;
          },
          py::return_value_policy::reference_internal)
      .def(
          "validate",
          [](const Params& p, std::optional<int> dof) {
            if (dof)
              p.validate(*dof);
            else
              p.validate();
          },
          py::arg("dof") = py::none())
      .def(
          "to_yaml",
          [](const Params& p, const std::string& comment) {
            return recognizer::to_yaml(p, comment);
          },
          py::arg("comment") = "")
      .def("advisories", &recognizer::advisories)
      .def("copy", [](const Params& p) { return p; })
      // A tuple: a list would be a copy, and p.c1[0] = 9 or p.c1.append(9) would change nothing.
      .def_property(
          "c1", [](const Params& p) { return py::tuple(py::cast(p.c1)); },
          [](Params& p, const py::handle& v) { set_one(p, "c1", v); })
      // The mode by name, set through set_param: an unknown name gets the library's message.
      .def_property(
          "c2_mode", [](const Params& p) { return std::string(recognizer::to_string(p.c2_mode)); },
          [](Params& p, const py::handle& mode) { set_one(p, "c2_mode", mode); })
      .def(py::self == py::self)
      .def("__repr__", &repr)
      .def(py::pickle([](const Params& p) -> py::object { return params_state(p); },
                      [](const py::object& state) { return params_from_state(state); }));
  // Each value checked as its keyword is (one at a time: a set of them may pass through an
  // invalid combination, as t1 and t2 moved one after the other), the whole set at every use.
  for (const auto& [key, member] :
       {std::pair{"a", &Params::a}, std::pair{"t1", &Params::t1}, std::pair{"t2", &Params::t2},
        std::pair{"s", &Params::s}, std::pair{"e_v", &Params::e_v}, std::pair{"e_f", &Params::e_f},
        std::pair{"dip", &Params::dip}, std::pair{"a_min", &Params::a_min},
        std::pair{"tau_r", &Params::tau_r}}) {
    params.def_property(
        key, [member = member](const Params& p) { return p.*member; },
        [name = std::string(key)](Params& p, const py::handle& v) { set_one(p, name, v); });
  }

  m.def("_recognize_arrays", &recognize_arrays, py::arg("t"), py::arg("dq"), py::arg("tau_ext"),
        py::arg("params") = py::none(), py::arg("min_dt_hint") = 1e-4,
        py::arg("allow_nan") = false);
  m.def("_recognize_log", &recognize_log, py::arg("log"), py::arg("params") = py::none());
  m.def("_last_input_addresses", [] { return g_last_inputs; });
  m.attr("REASONS") = [] {
    py::tuple t(recognizer::kReasonCount);
    for (int i = 0; i < recognizer::kReasonCount; ++i) {
      t[i] = std::string(recognizer::to_string(static_cast<recognizer::Reason>(i)));
    }
    return t;
  }();

  py::class_<PyRecognizer>(m, "_Recognizer")
      .def(py::init([](const py::handle& params, int dof, double hint) {
             return std::make_unique<PyRecognizer>(
                 recognizer::Recognizer(params_of(params), dof, hint));
           }),
           py::arg("params"), py::arg("dof"), py::arg("min_dt_hint") = 1e-4)
      .def("step",
           [](PyRecognizer& self, const py::handle& t_in, const py::handle& dq_in,
              const py::handle& tau_in) -> py::object {
             const double t = number_of(t_in, "Recognizer.step t");
             const Array dq = numbers_of(dq_in, "Recognizer.step dq");
             const Array tau = numbers_of(tau_in, "Recognizer.step tau_ext");
             const auto dof = static_cast<py::ssize_t>(self.r.dof());
             // A (dof, 1) or (1, dof) array is a mistake about what one sample is, not one sample.
             if (dq.ndim() != 1 || tau.ndim() != 1 || dq.size() != dof || tau.size() != dof) {
               throw InputError("Recognizer.step: dq and tau_ext need shape (" +
                                std::to_string(dof) + ",) each (one sample), got " + shape_of(dq) +
                                " and " + shape_of(tau));
             }
             const auto n = static_cast<std::size_t>(dof);
             const std::unique_lock<std::mutex> lock = lock_with_gil(self);
             if (auto e = self.r.step({t, std::span<const double>(dq.data(), n),
                                       std::span<const double>(tau.data(), n)})) {
               return event_tuple(*e);
             }
             return py::none();
           })
      .def("feed",
           [](PyRecognizer& self, const py::handle& t_in, const py::handle& dq_in,
              const py::handle& tau_in) {
             const Array t = numbers_of(t_in, "Recognizer.feed t");
             const Array dq = numbers_of(dq_in, "Recognizer.feed dq");
             const Array tau = numbers_of(tau_in, "Recognizer.feed tau_ext");
             if (check_shapes(t, dq, tau, "Recognizer.feed") != self.r.dof()) {
               throw InputError("Recognizer.feed: the arrays have " + std::to_string(dq.shape(1)) +
                                " joints, the recognizer " + std::to_string(self.r.dof()));
             }
             std::vector<Event> events;
             {
               // The GIL first, then the mutex, released in the reverse order: the holder of the
               // mutex never waits for the GIL here.
               const py::gil_scoped_release release;
               const std::lock_guard<std::mutex> lock(self.mutex);
               run(self.r, t.data(), dq.data(), tau.data(), t.shape(0), events);
             }
             return event_columns(events);
           })
      .def("reset",
           [](PyRecognizer& self) {
             const std::unique_lock<std::mutex> lock = lock_with_gil(self);
             self.r.reset();
           })
      .def_property_readonly("params",
                             [](PyRecognizer& self) {
                               const std::unique_lock<std::mutex> lock = lock_with_gil(self);
                               return self.r.params();
                             })
      .def_property_readonly("dof", [](const PyRecognizer& self) { return self.r.dof(); })
      .def_property_readonly("samples",
                             [](PyRecognizer& self) {
                               const std::unique_lock<std::mutex> lock = lock_with_gil(self);
                               return self.r.state().samples;
                             })
      .def_property_readonly("skipped", [](PyRecognizer& self) {
        const std::unique_lock<std::mutex> lock = lock_with_gil(self);
        return self.r.state().skipped;
      });
}

}  // namespace dteach::python
