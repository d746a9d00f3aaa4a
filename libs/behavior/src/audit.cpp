#include "dteach/behavior/audit.hpp"

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"

namespace dteach::behavior {

void AuditOptions::validate(int dof) const {
  teaching.validate(dof);
  playback.validate(dof);
}

Trajectory make_trajectory(const RecordedSegment& seg, int dof, int median_window, std::string name,
                           std::string source_log, std::string source_file, std::string robot) {
  Trajectory raw;
  const auto n = static_cast<Eigen::Index>(seg.size());
  raw.name = std::move(name);
  raw.t = Eigen::Map<const Eigen::VectorXd>(seg.t.data(), n);
  raw.q = Eigen::Map<const SampleMatrix>(seg.q.data(), n, dof);
  raw.tau_ext = Eigen::Map<const SampleMatrix>(seg.tau_ext.data(), n, dof);
  raw.dq = SampleMatrix::Zero(n, dof);
  raw.source_log = std::move(source_log);
  raw.source_file = std::move(source_file);
  raw.robot = std::move(robot);
  raw.end_reason = std::string(to_string(seg.end));
  return median_filter(raw, median_window);
}

// P10: open loop, the commands do not act on the data.
AuditSummary Audit(const log::JointLog& lg, const AuditOptions& options, const Trajectory* traj) {
  if (!lg.layout.has_channel(log::Channel::tau_ext)) {
    throw InputError("log '" + lg.meta.name +
                     "' has no tau_ext: estimate it first (dteach estimate LOG -o OUT)");
  }
  const int dof = lg.dof();
  AuditSummary out;
  out.rows = lg.size();
  out.decided = lg;
  out.decided.layout.has_state = true;
  out.decided.samples.state.resize(lg.size());
  if (lg.layout.has_state) out.disagreements = 0;
  auto row = [&](const SampleMatrix& m, log::Index i) {
    return std::span<const double>(m.data() + i * dof, static_cast<std::size_t>(dof));
  };
  auto record = [&](log::Index i, BehaviorState s, const EventBuffer& ev) {
    out.decided.samples.state[i] = static_cast<int>(s);
    if (lg.layout.has_state && lg.samples.state[i] != static_cast<int>(s)) ++out.disagreements;
    for (const Event& e : ev.view()) out.timeline.push_back(e);
  };
  if (traj != nullptr) {
    out.machine = "playback";
    if (traj->dof() != dof) {
      throw InputError("trajectory '" + traj->name + "' has " + std::to_string(traj->dof()) +
                       " joints but log '" + lg.meta.name + "' has " + std::to_string(dof));
    }
    PlaybackMachine m(options.playback, *traj);
    for (log::Index i = 0; i < lg.size(); ++i) {
      const PlaybackOutput& o =
          m.step({lg.t()[i], row(lg.q(), i), row(lg.dq(), i), row(lg.tau_ext(), i), false});
      record(i, o.state, o.events);
    }
  } else {
    out.machine = "teaching";
    TeachingMachine m(options.teaching, dof);
    auto take = [&](const TeachingOutput& o) {
      if (!o.segment_done) return;
      ++out.segments;
      out.trajectories.push_back(make_trajectory(m.segment(), dof, options.teaching.median_window,
                                                 "segment_" + std::to_string(out.segments),
                                                 lg.meta.name, "", lg.meta.robot));
    };
    for (log::Index i = 0; i < lg.size(); ++i) {
      const TeachingOutput& o =
          m.step({lg.t()[i], row(lg.q(), i), row(lg.dq(), i), row(lg.tau_ext(), i)});
      record(i, o.state, o.events);
      take(o);
    }
    if (lg.size() > 0) {
      const TeachingOutput& o = m.finish(lg.t()[lg.size() - 1]);
      for (const Event& e : o.events.view()) out.timeline.push_back(e);
      take(o);
    }
  }
  return out;
}

std::string AuditSummary::brief_report() const {
  std::string s = "audit (" + machine + ", open loop): " + std::to_string(rows) + " samples, " +
                  std::to_string(timeline.size()) + " events";
  if (machine == "teaching") s += ", " + std::to_string(segments) + " segments";
  if (disagreements >= 0)
    s += ", " + std::to_string(disagreements) + " samples where the recorded state differs";
  return s + "\n";
}

std::string AuditSummary::full_report() const { return brief_report() + format_table(timeline); }

}  // namespace dteach::behavior
