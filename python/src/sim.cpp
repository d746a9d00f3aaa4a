// dteach.simulate: a scenario (file, YAML text or a dict as JSON text) run by sim::Simulate, as
// `dteach synth scenario` runs it.
#include <optional>

#include "common.hpp"
#include "dteach/core/error.hpp"
#include "dteach/sim/scenario.hpp"

namespace dteach::python {

namespace {

py::tuple simulate(const std::string& source, bool is_file, std::optional<std::uint64_t> seed,
                   const py::handle& model, const std::filesystem::path& base_dir) {
  const std::shared_ptr<const model::RobotModel> m = model_of(model);
  PyLog out;
  std::string brief;
  {
    py::gil_scoped_release release;
    sim::Scenario sc;
    if (is_file) {
      sc = sim::load_scenario(source);
    } else {
      sc = sim::parse_scenario(source, "scenario text");
      sim::load_references(sc, base_dir);
    }
    if (seed) sc.seed = *seed;
    sim::ScenarioSummary s = sim::Simulate(sc, m.get());
    if (!s.ok()) {
      throw Error("simulate " + sc.name + ": " + std::string(sim::to_string(s.status)) + ": " +
                  s.message);
    }
    brief = s.brief_report();
    *out.log = std::move(s.log);
  }
  return py::make_tuple(out, brief);
}

}  // namespace

void bind_sim(py::module_& m) {
  m.def("_simulate", &simulate, py::arg("source"), py::arg("is_file"), py::arg("seed"),
        py::arg("model"), py::arg("base_dir"));
}

}  // namespace dteach::python
