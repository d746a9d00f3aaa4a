// dteach.score: libs/scoring over files (scoring::score, as `dteach score`) or Logs in memory
// (scoring::score_log on each); the summary goes to Python as its JSON document (schema
// dteach.score/1, the CLI's `--json`) plus the text reports.
#include "common.hpp"
#include "dteach/scoring/scoring.hpp"

namespace dteach::python {

namespace {

bool all_logs(const py::handle& logs) {
  if (py::isinstance<PyLog>(logs)) return true;
  if (py::isinstance<py::str>(logs) || !py::isinstance<py::sequence>(logs)) return false;
  bool any = false;
  for (const py::handle& l : logs) {
    if (!py::isinstance<PyLog>(l)) return false;
    any = true;
  }
  return any;
}

py::dict score(const py::handle& logs, const py::handle& params, double tol,
               const py::handle& columns, bool allow_nan, bool keep_going,
               const py::handle& progress_callback) {
  scoring::ScoreOptions o;
  o.tol = tol;
  o.allow_nan = allow_nan;
  o.columns = columns_of(columns);
  o.keep_going = keep_going;
  // Per-state sets as `dteach score --params` reads them: the locked set is the scored params.
  const recognizer::ParamSets sets = sets_of(params);
  const recognizer::Params& p = sets.locked;
  if (sets.per_state()) o.force_free = sets.force_free;
  o.validate();
  p.validate();
  const Progress progress = progress_of(progress_callback, "score");
  scoring::ScoreSummary s;
  if (all_logs(logs)) {
    std::vector<PyLog> in;
    if (py::isinstance<PyLog>(logs)) {
      in.push_back(logs.cast<PyLog>());
    } else {
      for (const py::handle& l : logs) in.push_back(l.cast<PyLog>());
    }
    py::gil_scoped_release release;
    s.params = p;
    s.options = o;
    // Logs, as scoring::score counts them.
    const auto total = static_cast<std::int64_t>(in.size());
    progress(0, total);
    for (std::int64_t k = 0; k < total; ++k) {
      const PyLog& l = in[static_cast<std::size_t>(k)];
      scoring::accumulate(s, scoring::score_log(*l.log, l.file, p, o));
      progress(k + 1, total);
    }
  } else {
    const std::vector<std::filesystem::path> paths = paths_of(logs);
    py::gil_scoped_release release;
    s = scoring::score(paths, p, o, progress);
  }
  py::dict d;
  d["json"] = json_loads(s.to_json());
  d["brief"] = s.brief_report();
  d["full"] = s.full_report();
  d["warnings"] = s.warnings();
  d["skipped"] = s.skipped;
  return d;
}

}  // namespace

void bind_scoring(py::module_& m) {
  m.def("_score", &score, py::arg("logs"), py::arg("params") = py::none(),
        py::arg("tol") = scoring::ScoreOptions{}.tol, py::arg("columns") = py::none(),
        py::arg("allow_nan") = false, py::arg("keep_going") = false,
        py::arg("progress") = py::none());
}

}  // namespace dteach::python
