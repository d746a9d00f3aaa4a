// dteach.ParamSets: the per-state recognizer parameter sets of a calibration (libs/recognizer
// param_sets.hpp: `recognizer.locked:` / `recognizer.force_free:` over the base map).
#include <pybind11/operators.h>

#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/recognizer/params_io.hpp"

namespace dteach::python {

namespace {

using recognizer::Params;
using recognizer::ParamSets;

/// ParamSets(base=None, locked=None, force_free=None): each state's set is its argument, else
/// `base`, else Table 2 (a file's sections override its base map the same way).
ParamSets make_sets(const py::handle& base, const py::handle& locked, const py::handle& free) {
  const Params b = params_of(base);
  return {locked.is_none() ? b : params_of(locked), free.is_none() ? b : params_of(free)};
}

std::string sets_repr(const py::object& self) {
  const auto& s = self.cast<const ParamSets&>();
  const std::string locked = py::repr(self.attr("locked")).cast<std::string>();
  if (!s.per_state()) return "dteach.ParamSets(" + locked + ")";
  return "dteach.ParamSets(locked=" + locked +
         ", force_free=" + py::repr(self.attr("force_free")).cast<std::string>() + ")";
}

}  // namespace

void bind_param_sets(py::module_& m) {
  py::class_<ParamSets>(m, "ParamSets")
      .def(py::init(&make_sets), py::arg("base") = py::none(), py::kw_only(),
           py::arg("locked") = py::none(), py::arg("force_free") = py::none())
      .def_static("load", &recognizer::load_param_sets, py::arg("path"))
      .def_static("from_yaml", &recognizer::parse_param_sets, py::arg("text"),
                  py::arg("origin") = "<string>")
      .def_readwrite("locked", &ParamSets::locked)
      .def_readwrite("force_free", &ParamSets::force_free)
      .def_property_readonly("per_state", &ParamSets::per_state)
      .def("validate", &ParamSets::validate)
      .def(
          "to_yaml",
          [](const ParamSets& s, const std::string& comment) {
            return recognizer::to_yaml(s, comment);
          },
          py::arg("comment") = "")
      .def("copy", [](const ParamSets& s) { return s; })
      .def(py::self == py::self)
      .def("__repr__", &sets_repr)
      // Each set as Params pickles it: a copy is the object as it was, validated or not.
      .def(py::pickle(
          [](const ParamSets& s) -> py::object {
            return py::make_tuple(params_state(s.locked), params_state(s.force_free));
          },
          [](const py::object& state) {
            // Pickles made before the tuple state hold the YAML text.
            if (py::isinstance<py::str>(state)) {
              return recognizer::parse_param_sets(state.cast<std::string>(), "<pickle>");
            }
            const auto t = state.cast<py::tuple>();
            if (t.size() != 2) {
              throw py::type_error("ParamSets pickle: expected 2 sets, got " +
                                   std::to_string(t.size()));
            }
            return ParamSets{params_from_state(t[0]), params_from_state(t[1])};
          }));
}

}  // namespace dteach::python
