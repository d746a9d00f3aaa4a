#include "dteach/behavior/trajectory.hpp"

#include <algorithm>
#include <cmath>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach::behavior {

void Trajectory::validate(const Where& where) const {
  if (size() < 1) throw InputError(context_message(where, "trajectory has no points"));
  if (q.rows() != size() || dq.rows() != size() || tau_ext.rows() != size() || q.cols() < 1 ||
      dq.cols() != q.cols() || tau_ext.cols() != q.cols()) {
    throw InputError(context_message(where, "trajectory channels disagree in size with its " +
                                                std::to_string(size()) + " timestamps"));
  }
  for (Eigen::Index i = 0; i < size(); ++i) {
    if (!std::isfinite(t[i]) || (i > 0 && !(t[i] > t[i - 1]))) {
      throw InputError(context_message(where, "trajectory point " + std::to_string(i) +
                                                  ": t = " + format_shortest(t[i]) +
                                                  " is not finite and after the previous point"));
    }
    if (!q.row(i).allFinite() || !dq.row(i).allFinite()) {
      throw InputError(context_message(
          where, "trajectory point " + std::to_string(i) + " has a non-finite q or dq"));
    }
  }
}

namespace {

void differentiate(const Eigen::VectorXd& t, const SampleMatrix& q, SampleMatrix& dq) {
  const Eigen::Index n = t.size();
  dq.setZero(n, q.cols());
  if (n < 2) return;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = i == 0 ? 0 : i - 1;
    const Eigen::Index b = i == n - 1 ? n - 1 : i + 1;
    dq.row(i) = (q.row(b) - q.row(a)) / (t[b] - t[a]);
  }
}

}  // namespace

// T5: symmetric shrinking at the ends keeps the first and last points; dq from the filtered q.
Trajectory median_filter(const Trajectory& raw, int window) {
  if (window < 1 || window % 2 == 0) {
    throw ConfigError("median filter window = " + std::to_string(window) +
                      ": must be odd and >= 1");
  }
  Trajectory out = raw;
  out.filter = "median";
  out.filter_window = window;
  const Eigen::Index n = raw.size();
  const Eigen::Index half = window / 2;
  std::vector<double> buf(static_cast<std::size_t>(window));
  for (Eigen::Index j = 0; j < raw.q.cols(); ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index h = std::min({half, i, n - 1 - i});
      const auto m = static_cast<std::size_t>(2 * h + 1);
      for (Eigen::Index k = -h; k <= h; ++k) buf[static_cast<std::size_t>(k + h)] = raw.q(i + k, j);
      std::nth_element(buf.begin(), buf.begin() + static_cast<std::ptrdiff_t>(m / 2),
                       buf.begin() + static_cast<std::ptrdiff_t>(m));
      out.q(i, j) = buf[m / 2];
    }
  }
  differentiate(out.t, out.q, out.dq);
  return out;
}

Trajectory select_via_points(const Trajectory& traj, int n) {
  if (n < 2) throw ConfigError("via points = " + std::to_string(n) + ": must be >= 2");
  if (n >= traj.size()) return traj;
  Trajectory out = traj;
  out.t.resize(n);
  out.q.resize(n, traj.q.cols());
  out.dq.resize(n, traj.q.cols());
  out.tau_ext.resize(n, traj.q.cols());
  for (int k = 0; k < n; ++k) {
    const auto i = static_cast<Eigen::Index>(
        std::llround(static_cast<double>(k) * static_cast<double>(traj.size() - 1) / (n - 1)));
    out.t[k] = traj.t[i];
    out.q.row(k) = traj.q.row(i);
    out.dq.row(k).setZero();
    out.tau_ext.row(k) = traj.tau_ext.row(i);
  }
  return out;
}

log::JointLog to_log(const Trajectory& traj) {
  log::JointLog lg;
  lg.meta.name = traj.name;
  lg.meta.robot = traj.robot;
  lg.meta.dof = traj.dof();
  if (traj.size() > 1)
    lg.meta.nominal_rate_hz = std::round(static_cast<double>(traj.size() - 1) / traj.duration());
  lg.meta.source = "dteach teach";
  lg.meta.extra["trajectory_version"] = std::to_string(kTrajectoryVersion);
  lg.meta.extra["trajectory_source_log"] = traj.source_log;
  lg.meta.extra["trajectory_source_file"] = traj.source_file;
  lg.meta.extra["trajectory_filter"] = traj.filter;
  lg.meta.extra["trajectory_filter_window"] = std::to_string(traj.filter_window);
  lg.meta.extra["trajectory_end_reason"] = traj.end_reason;
  if (traj.size() > 0) {
    lg.meta.extra["trajectory_t_first"] = format_shortest(traj.t[0]);
    lg.meta.extra["trajectory_t_last"] = format_shortest(traj.t[traj.size() - 1]);
  }
  lg.layout.dof = traj.dof();
  lg.layout.set_channel(log::Channel::tau_ext, true);
  lg.samples.resize(lg.layout, traj.size());
  lg.samples.t = traj.t;
  lg.samples[log::Channel::q] = traj.q;
  lg.samples[log::Channel::dq] = traj.dq;
  lg.samples[log::Channel::tau_ext] = traj.tau_ext;
  return lg;
}

Trajectory from_log(const log::JointLog& lg, const Where& where) {
  const auto v = lg.meta.extra.find("trajectory_version");
  if (v == lg.meta.extra.end()) {
    throw InputError(context_message(where,
                                     "not a trajectory (no trajectory_version metadata): "
                                     "record one with `dteach teach`"));
  }
  if (v->second != std::to_string(kTrajectoryVersion)) {
    throw InputError(context_message(where, "trajectory_version " + v->second + ": expected " +
                                                std::to_string(kTrajectoryVersion)));
  }
  if (!lg.layout.has_channel(log::Channel::tau_ext)) {
    throw InputError(context_message(where, "trajectory without a tau_ext dataset"));
  }
  auto get = [&](const char* k) {
    const auto it = lg.meta.extra.find(k);
    return it == lg.meta.extra.end() ? std::string() : it->second;
  };
  Trajectory tr;
  tr.name = lg.meta.name;
  tr.robot = lg.meta.robot;
  tr.t = lg.t();
  tr.q = lg.q();
  tr.dq = lg.dq();
  tr.tau_ext = lg.tau_ext();
  tr.source_log = get("trajectory_source_log");
  tr.source_file = get("trajectory_source_file");
  tr.filter = get("trajectory_filter");
  tr.end_reason = get("trajectory_end_reason");
  const std::string w = get("trajectory_filter_window");
  tr.filter_window = w.empty() ? 1 : std::atoi(w.c_str());
  tr.validate(where);
  return tr;
}

void write_trajectories(const std::filesystem::path& target, std::span<const Trajectory> segments,
                        const log::Hdf5WriteOptions& options) {
  std::vector<log::JointLog> logs;
  logs.reserve(segments.size());
  for (const Trajectory& s : segments) logs.push_back(to_log(s));
  log::write_hdf5(target, logs, options);
}

std::size_t last_segment(std::span<const std::string> names) noexcept {
  std::size_t best = 0;
  bool best_num = false;
  unsigned long long best_v = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string& n = names[i];
    std::size_t d = n.size();
    while (d > 0 && n[d - 1] >= '0' && n[d - 1] <= '9') --d;
    // Up to 18 digits fit; longer suffixes saturate (they still rank above shorter ones).
    const bool num = d < n.size();
    unsigned long long v = 0;
    for (std::size_t c = d; c < n.size(); ++c)
      v = v > 99999999999999999ULL ? v : v * 10 + static_cast<unsigned>(n[c] - '0');
    if (i == 0 || (num && !best_num) || (num == best_num && (!num || v >= best_v))) {
      best = i, best_num = num, best_v = v;
    }
  }
  return best;
}

Trajectory read_trajectory(const std::filesystem::path& file, std::string_view name) {
  const std::vector<std::filesystem::path> paths{file};
  const std::vector<log::LogRef> refs = log::list_logs(paths);
  if (refs.empty())
    throw InputError(context_message({file.string(), "", -1, ""}, "holds no trajectory"));
  std::vector<std::string> names;
  names.reserve(refs.size());
  for (const auto& r : refs) names.push_back(r.log);
  const log::LogRef* pick = &refs[last_segment(names)];
  if (!name.empty()) {
    pick = nullptr;
    for (const auto& r : refs) {
      if (r.log == name) pick = &r;
    }
    if (pick == nullptr) {
      std::string have;
      for (const auto& r : refs) have += (have.empty() ? "" : ", ") + r.log;
      throw InputError(context_message({file.string(), std::string(name), -1, ""},
                                       "no such segment (the file holds: " + have + ")"));
    }
  }
  const log::JointLog lg = log::read_log(*pick);
  return from_log(lg, {file.string(), pick->log, -1, ""});
}

}  // namespace dteach::behavior
