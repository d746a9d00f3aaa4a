// dteach.Params, recognize() over numpy arrays or a Log, and the streaming Recognizer
// (libs/recognizer; a Log goes through scoring::recognize_by_state, as `dteach recognize` does).
#include <array>
#include <cstdint>

#include <pybind11/operators.h>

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
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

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

/// (n,) times and two (n, dof) arrays; InputError naming the argument otherwise.
int check_shapes(const Array& t, const Array& dq, const Array& tau) {
  if (t.ndim() != 1) throw InputError("recognize: t must be 1-D (one time per sample) [s]");
  const py::ssize_t n = t.shape(0);
  for (const auto& [a, name] : {std::pair{&dq, "dq"}, std::pair{&tau, "tau_ext"}}) {
    if (a->ndim() != 2 || a->shape(0) != n) {
      throw InputError(std::string("recognize: ") + name + " must have shape (" +
                       std::to_string(n) + ", dof), one row per sample of t");
    }
  }
  if (dq.shape(1) != tau.shape(1)) {
    throw InputError("recognize: dq has " + std::to_string(dq.shape(1)) + " joints, tau_ext " +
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

py::dict recognize_arrays(const Array& t, const Array& dq, const Array& tau,
                          const py::handle& params, double min_dt_hint, bool allow_nan) {
  const int dof = check_shapes(t, dq, tau);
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

Params make_params(const py::kwargs& kw);

/// Applies `key = value` through recognizer::set_param, so keys and values are checked (and
/// refused with the library's messages) exactly as `--set key=value` is. Numbers are passed in
/// shortest round-trip form: bit-exact.
void set_one(Params& p, const std::string& key, const py::handle& value) {
  std::string text;
  const bool many = !py::isinstance<py::str>(value) &&
                    (py::isinstance<py::sequence>(value) || py::isinstance<py::array>(value));
  try {
    if (py::isinstance<py::str>(value)) {
      text = value.cast<std::string>();
    } else if (many) {
      for (const py::handle& v : value)
        text += (text.empty() ? "" : ",") + format_shortest(v.cast<double>());
    } else {
      text = format_shortest(value.cast<double>());
    }
  } catch (const py::cast_error&) {
    // pybind11's own message names neither the key nor the value.
    throw py::type_error("Params " + key + " = " + py::repr(value).cast<std::string>() +
                         (many ? ": expected a sequence of numbers" : ": expected a number") +
                         " (or its text, as --set takes it)");
  }
  recognizer::set_param(p, key, text);
}

Params make_params(const py::kwargs& kw) {
  Params p;
  for (const auto& [k, v] : kw) set_one(p, k.cast<std::string>(), v);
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

/// The streaming recognizer for live use: one sample per step().
struct PyRecognizer {
  recognizer::Recognizer r;
};

}  // namespace

void bind_recognizer(py::module_& m) {
  py::class_<Params>(m, "Params")
      .def(py::init(&make_params))
      .def_static("load", &recognizer::load_params, py::arg("path"))
      .def_static("from_yaml", &recognizer::parse_params, py::arg("text"),
                  py::arg("origin") = "<string>")
      .def("set", [](Params& p, const py::args& assignments, const py::kwargs& kw) -> Params& {
        for (const py::handle& a : assignments) recognizer::set_param(p, a.cast<std::string>());
        for (const auto& [k, v] : kw) set_one(p, k.cast<std::string>(), v);
        return p;
      }, py::return_value_policy::reference_internal)
      .def("validate", [](const Params& p, std::optional<int> dof) {
        if (dof) p.validate(*dof); else p.validate();
      }, py::arg("dof") = py::none())
      .def("to_yaml",
           [](const Params& p, const std::string& comment) { return recognizer::to_yaml(p, comment); },
           py::arg("comment") = "")
      .def("advisories", &recognizer::advisories)
      .def("copy", [](const Params& p) { return p; })
      .def_readwrite("c1", &Params::c1)
      .def_readwrite("a", &Params::a)
      .def_readwrite("t1", &Params::t1)
      .def_readwrite("t2", &Params::t2)
      .def_readwrite("s", &Params::s)
      .def_readwrite("e_v", &Params::e_v)
      .def_readwrite("e_f", &Params::e_f)
      .def_readwrite("dip", &Params::dip)
      // The mode by name, set through set_param: an unknown name gets the library's message.
      .def_property(
          "c2_mode", [](const Params& p) { return std::string(recognizer::to_string(p.c2_mode)); },
          [](Params& p, const std::string& mode) { recognizer::set_param(p, "c2_mode", mode); })
      .def_readwrite("a_min", &Params::a_min)
      .def_readwrite("tau_r", &Params::tau_r)
      .def(py::self == py::self)
      .def("__repr__", &repr)
      .def(py::pickle([](const Params& p) { return recognizer::to_yaml(p); },
                      [](const std::string& y) { return recognizer::parse_params(y, "<pickle>"); }));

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
             return PyRecognizer{recognizer::Recognizer(params_of(params), dof, hint)};
           }),
           py::arg("params"), py::arg("dof"), py::arg("min_dt_hint") = 1e-4)
      .def("step", [](PyRecognizer& self, double t, const Array& dq, const Array& tau) -> py::object {
        const auto dof = static_cast<py::ssize_t>(self.r.dof());
        // A (dof, 1) or (1, dof) array is a mistake about what one sample is, not one sample.
        if (dq.ndim() != 1 || tau.ndim() != 1 || dq.size() != dof || tau.size() != dof) {
          const auto shape = [](const Array& a) {
            std::string s = "(";
            for (py::ssize_t k = 0; k < a.ndim(); ++k) {
              s += (k == 0 ? "" : ", ") + std::to_string(a.shape(k));
            }
            return s + (a.ndim() == 1 ? ",)" : ")");
          };
          throw InputError("Recognizer.step: dq and tau_ext need shape (" + std::to_string(dof) +
                           ",) each (one sample), got " + shape(dq) + " and " + shape(tau));
        }
        const auto n = static_cast<std::size_t>(dof);
        if (auto e = self.r.step({t, std::span<const double>(dq.data(), n),
                                  std::span<const double>(tau.data(), n)})) {
          return event_tuple(*e);
        }
        return py::none();
      })
      .def("feed", [](PyRecognizer& self, const Array& t, const Array& dq, const Array& tau) {
        if (check_shapes(t, dq, tau) != self.r.dof()) {
          throw InputError("Recognizer.feed: the arrays have " + std::to_string(dq.shape(1)) +
                           " joints, the recognizer " + std::to_string(self.r.dof()));
        }
        std::vector<Event> events;
        {
          py::gil_scoped_release release;
          run(self.r, t.data(), dq.data(), tau.data(), t.shape(0), events);
        }
        return event_columns(events);
      })
      .def("reset", [](PyRecognizer& self) { self.r.reset(); })
      .def_property_readonly("params", [](const PyRecognizer& self) { return self.r.params(); })
      .def_property_readonly("dof", [](const PyRecognizer& self) { return self.r.dof(); })
      .def_property_readonly("samples", [](const PyRecognizer& self) { return self.r.state().samples; })
      .def_property_readonly("skipped", [](const PyRecognizer& self) { return self.r.state().skipped; });
}

}  // namespace dteach::python
