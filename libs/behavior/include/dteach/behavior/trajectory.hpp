#pragma once
/// The taught trajectory: the points recorded in force-free (paper Section IV.B), median-filtered
/// and saved when the robot locks. Stored as a joint log of the HDF5 v1 format (one group per
/// segment) with trajectory metadata: docs/formats.md, "Trajectory files".
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/types.hpp"
#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"

namespace dteach::behavior {

inline constexpr int kTrajectoryVersion = 1;

/// One taught segment. Times are the source log's clock (playback uses t - t[0]).
struct Trajectory {
  std::string name = "segment_1";  ///< HDF5 group name
  Eigen::VectorXd t;               ///< [s], strictly increasing
  SampleMatrix q;                  ///< [rad], points x dof
  SampleMatrix dq;                 ///< [rad/s], from the filtered q (central differences)
  SampleMatrix tau_ext;            ///< contact torque felt while teaching [Nm] (as recorded)
  std::string source_log;          ///< name of the log the points were recorded in
  std::string source_file;         ///< file (or scenario) that log came from, if known
  std::string robot;               ///< robot model of the source log
  std::string filter = "median";   ///< filter applied to q
  int filter_window = 1;           ///< [samples], odd; 1 = unfiltered
  std::string end_reason;          ///< what ended the segment (a Trigger name)

  [[nodiscard]] Eigen::Index size() const noexcept { return t.size(); }
  [[nodiscard]] int dof() const noexcept { return static_cast<int>(q.cols()); }
  [[nodiscard]] double duration() const noexcept { return size() > 0 ? t[size() - 1] - t[0] : 0.0; }
  /// InputError naming `where` if empty, sizes disagree, t not strictly increasing, or a value
  /// is not finite.
  void validate(const Where& where) const;
};

/// Per-joint running median of q over `window` samples (odd, >= 1), shrunk symmetrically at
/// the ends (so the first and last points are kept), then dq by central differences of the
/// filtered q on its own timestamps. ConfigError for an even or non-positive window.
[[nodiscard]] Trajectory median_filter(const Trajectory& raw, int window);

/// `n` (>= 2) via points of `traj`, evenly spaced in index, first and last included (all points
/// when n >= size). For the via-point mode.
[[nodiscard]] Trajectory select_via_points(const Trajectory& traj, int n);

/// The trajectory as a joint log (q, dq, tau_ext; metadata extra trajectory_*).
[[nodiscard]] log::JointLog to_log(const Trajectory& traj);
/// A trajectory from a log written by to_log(); InputError naming `where` for a log that is not
/// a trajectory (no trajectory_version) or of another version.
[[nodiscard]] Trajectory from_log(const log::JointLog& lg, const Where& where);

/// Writes the segments into one new HDF5 file, atomically.
void write_trajectories(const std::filesystem::path& target, std::span<const Trajectory> segments,
                        const log::Hdf5WriteOptions& options = {});
/// Index of "the last" segment among group names: the largest numeric suffix (segment_10 after
/// segment_9, whatever the file's name order); names without one rank below numbered ones, ties
/// go to the later name. `names` must not be empty.
[[nodiscard]] std::size_t last_segment(std::span<const std::string> names) noexcept;
/// Reads one segment: the group `name`, or the last one (last_segment) when empty.
[[nodiscard]] Trajectory read_trajectory(const std::filesystem::path& file,
                                         std::string_view name = {});

}  // namespace dteach::behavior
