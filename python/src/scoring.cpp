// dteach.score: libs/scoring over files (scoring::score, as `dteach score`) or Logs in memory
// (scoring::score over MemoryLogs); the summary goes to Python as its JSON document (schema
// dteach.score/1, the CLI's `--json`) plus the text reports.
#include "dteach/scoring/scoring.hpp"

#include <algorithm>
#include <thread>

#include "common.hpp"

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
               const py::handle& progress_callback, int threads) {
  scoring::ScoreOptions o;
  // 0: all hardware threads, as the CLI's --threads auto.
  o.threads =
      threads > 0 ? threads : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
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
    // `in` holds the logs' shared pointers while the workers read them.
    std::vector<scoring::MemoryLog> memory;
    for (const PyLog& l : in) memory.push_back({l.log.get(), l.file});
    py::gil_scoped_release release;
    s = scoring::score(memory, p, o, progress);
  } else {
    const std::vector<std::filesystem::path> paths = paths_of(logs, "score logs");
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
        py::arg("progress") = py::none(), py::arg("threads") = 0);
}

}  // namespace dteach::python
