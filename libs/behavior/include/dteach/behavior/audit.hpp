#pragma once
/// Open-loop audit of a recorded session: the recognizer and a state machine run over the log's
/// samples (t, q, dq, tau_ext) and say what the behaviour would have decided. The machine's
/// commands do not act on the data (open loop): a disagreement with the recorded state column is
/// what the audit is for.
#include <string>
#include <vector>

#include "dteach/behavior/defaults.hpp"
#include "dteach/behavior/events.hpp"
#include "dteach/behavior/playback.hpp"
#include "dteach/behavior/teaching.hpp"
#include "dteach/behavior/trajectory.hpp"
#include "dteach/log/log.hpp"

namespace dteach::behavior {

struct AuditOptions {
  TeachingParams teaching = default_teaching_params();  ///< used without a trajectory
  PlaybackParams playback = default_playback_params();  ///< used with one
  void validate(int dof) const;
};

struct AuditSummary {
  std::string machine;  ///< "teaching" or "playback"
  std::vector<Event> timeline;
  log::JointLog decided;  ///< the input log with its state column replaced by the decisions
  long long rows = 0;
  long long disagreements = -1;  ///< rows whose recorded state differs (-1: the log has none)
  long long segments = 0;        ///< teaching: segments that would have been saved
  std::vector<Trajectory> trajectories;  ///< teaching: those segments, filtered
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Needs tau_ext (InputError as scoring::require_recognizable says). With `traj` the playback
/// machine runs, else the teaching machine.
[[nodiscard]] AuditSummary Audit(
    const log::JointLog& lg, const AuditOptions& options,  // NOLINT(readability-identifier-naming)
    const Trajectory* traj = nullptr);

/// Builds the filtered trajectory of a recorded segment (median filter of the params' window).
[[nodiscard]] Trajectory make_trajectory(const RecordedSegment& seg, int dof, int median_window,
                                         std::string name, std::string source_log,
                                         std::string source_file, std::string robot);

}  // namespace dteach::behavior
