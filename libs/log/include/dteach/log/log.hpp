#pragma once
/// The joint-log data model: what a torque-controlled arm records, plus labels.
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/types.hpp"

namespace dteach::log {

struct ColumnMap;  // columns.hpp

using Index = Eigen::Index;

inline constexpr int kSchemaVersion = 1;

/// Behaviour state at a sample. Codes are part of the file formats (docs/formats.md): never renumber.
enum class BehaviorState : std::int32_t {
  closed = 0,
  locked = 1,
  force_free = 2,
  compliant = 3,
  tracking = 4,
  back_to_start = 5,
  via_point = 6,
  emergency_stop = 7,
  done = 8,
};
inline constexpr int kBehaviorStateCount = 9;

[[nodiscard]] std::string_view to_string(BehaviorState s) noexcept;
/// Accepts the name ("force_free") or the decimal code ("2").
[[nodiscard]] std::optional<BehaviorState> parse_behavior_state(std::string_view text) noexcept;
[[nodiscard]] bool is_behavior_state_code(std::int64_t code) noexcept;

/// Kind of a labelled interval. Codes are part of the file formats: never renumber.
enum class LabelKind : std::int32_t {
  double_tap = 0,
  single_tap = 1,
  pseudo_double_tap = 2,
  push = 3,
  collision = 4,
  teaching = 5,
  release = 6,
  noise = 7,
};
inline constexpr int kLabelKindCount = 8;

[[nodiscard]] std::string_view to_string(LabelKind k) noexcept;
/// Accepts the name only ("double_tap").
[[nodiscard]] std::optional<LabelKind> parse_label_kind(std::string_view text) noexcept;
[[nodiscard]] bool is_label_kind_code(std::int64_t code) noexcept;

/// A labelled interval of a log.
struct Label {
  LabelKind kind = LabelKind::noise;
  double t_start = 0.0;  ///< interval start [s], same clock as the log's t
  double t_end = 0.0;    ///< interval end [s], >= t_start
  int joint = 0;         ///< 1-based receptor joint; 0 = not given

  friend bool operator==(const Label&, const Label&) = default;
};

/// Descriptive metadata of one log.
struct Metadata {
  std::string name;              ///< log name: HDF5 group name, or CSV file stem
  std::string robot;             ///< robot model, free text (e.g. "panda")
  int dof = 0;                   ///< number of joints
  double nominal_rate_hz = 0.0;  ///< nominal sample rate [Hz]; 0 = unknown
  std::string source;            ///< where the data came from (recorder, simulator + seed, ...)
  int schema_version = kSchemaVersion;
  /// Other `key: value` metadata, preserved verbatim through conversions.
  std::map<std::string, std::string> extra;

  friend bool operator==(const Metadata&, const Metadata&) = default;
};

/// Motor logs: the log format has no motor channels, so motor position, velocity and torque
/// (theta, dtheta, tau_m) travel in the q, dq and tau_J columns of a companion log named
/// `<link log>` + kMotorLogSuffix whose metadata extra has kLogKindKey: kLogKindMotor
/// (docs/identification.md). Written by `dteach synth excitation`, read by `dteach identify`,
/// passed through unchanged by `dteach estimate`.
inline constexpr const char* kMotorLogSuffix = "_motor";
inline constexpr const char* kLogKindKey = "dteach_log_kind";
inline constexpr const char* kLogKindMotor = "motor";
/// Whether a log is a motor log: its metadata extra says kLogKindKey: kLogKindMotor. The tag
/// decides, not the name: a log only named `<x>_motor` holds link-side data.
[[nodiscard]] bool is_motor_log(const Metadata& meta) noexcept;
/// The motor log's name for a link log: `<link>` + kMotorLogSuffix.
[[nodiscard]] std::string motor_log_name(std::string_view link_log);

/// The per-joint channels a log can carry. q and dq are mandatory; at least one torque is.
enum class Channel : int { q = 0, dq, tau_J, tau_ext, tau_ext_true };
inline constexpr int kChannelCount = 5;
inline constexpr std::array<Channel, kChannelCount> kAllChannels = {
    Channel::q, Channel::dq, Channel::tau_J, Channel::tau_ext, Channel::tau_ext_true};
/// Dataset name in HDF5 and column prefix in CSV ("tau_ext" -> tau_ext1..tau_extN).
[[nodiscard]] std::string_view channel_name(Channel c) noexcept;
/// Unit of the channel, for messages and docs.
[[nodiscard]] std::string_view channel_unit(Channel c) noexcept;

/// Which optional parts a log has.
struct Layout {
  int dof = 0;
  std::array<bool, kChannelCount> has{true, true, false, false, false};
  bool has_state = false;

  [[nodiscard]] bool has_channel(Channel c) const noexcept { return has[static_cast<int>(c)]; }
  void set_channel(Channel c, bool present) noexcept { has[static_cast<int>(c)] = present; }
  friend bool operator==(const Layout&, const Layout&) = default;
};

/// A block of consecutive samples (or a whole log). Absent channels have 0 rows.
struct SampleBlock {
  Index first = 0;                                  ///< index of the first row in its log
  Eigen::VectorXd t;                                ///< time [s]
  std::array<SampleMatrix, kChannelCount> channel;  ///< indexed by Channel; rows x dof
  Eigen::VectorXi state;                            ///< BehaviorState codes; empty when absent

  [[nodiscard]] Index rows() const noexcept { return t.size(); }
  [[nodiscard]] SampleMatrix& operator[](Channel c) noexcept { return channel[static_cast<int>(c)]; }
  [[nodiscard]] const SampleMatrix& operator[](Channel c) const noexcept {
    return channel[static_cast<int>(c)];
  }
  /// Resizes every present channel of `layout` to `rows`, absent ones to 0 rows.
  void resize(const Layout& layout, Index rows);
};

/// A whole log in memory.
struct JointLog {
  Metadata meta;
  Layout layout;
  SampleBlock samples;  ///< samples.first == 0
  std::vector<Label> labels;

  [[nodiscard]] Index size() const noexcept { return samples.rows(); }
  [[nodiscard]] int dof() const noexcept { return layout.dof; }
  [[nodiscard]] const Eigen::VectorXd& t() const noexcept { return samples.t; }
  [[nodiscard]] const SampleMatrix& q() const noexcept { return samples[Channel::q]; }
  [[nodiscard]] const SampleMatrix& dq() const noexcept { return samples[Channel::dq]; }
  [[nodiscard]] const SampleMatrix& tau_J() const noexcept { return samples[Channel::tau_J]; }
  [[nodiscard]] const SampleMatrix& tau_ext() const noexcept { return samples[Channel::tau_ext]; }
};

/// Which clock of a ROS 2 bag becomes the log's time (docs/formats.md "ROS 2 bags").
enum class BagTime {
  header,   ///< the message's header stamp (when the robot state was sampled)
  receive,  ///< the bag's receive time (when the recorder got the message)
};

/// How a ROS 2 bag (a rosbag2 directory or a bare .mcap / .db3 file) becomes a log.
struct BagOptions {
  /// The topic to read; empty: the one FrankaState topic, else the one JointState topic.
  std::string topic;
  BagTime time = BagTime::header;
  /// The robot's joint names in the log's joint order: JointState values are matched to them by
  /// name. Empty: the Panda's panda_joint1..panda_joint7. (The log library knows no robot model:
  /// the tools fill this from theirs.)
  std::vector<std::string> joint_names;
  /// The log's `robot` metadata; empty: "panda" when joint_names is empty, else none.
  std::string robot;
};

/// Options shared by readers.
struct ReadOptions {
  /// Accept NaN/Inf sample values (they are still counted and reported).
  bool allow_nan = false;
  /// How the columns of a CSV log in another layout become channels (columns.hpp); null = the
  /// native layout. HDF5 logs refuse a map (their layout is dteach's own).
  std::shared_ptr<const ColumnMap> columns = nullptr;
  /// ROS 2 bags only: topic, clock and joint names.
  BagOptions bag = {};
};

/// Checks a log's layout and metadata: dof >= 1 and <= kMaxJoints, at least one torque channel,
/// metadata dof equal to the layout's. Throws InputError with `where`.
void validate_layout(const Layout& layout, const Metadata& meta, const Where& where);

/// Checks labels against a log's time range [t_first, t_last] and dof: t_end >= t_start, both
/// finite and inside the range, joint in 0..dof. Throws InputError naming the label's index.
void validate_labels(std::span<const Label> labels, double t_first, double t_last, int dof,
                     const Where& where);

/// Streaming sample checks shared by every reader: timestamps finite and strictly increasing
/// (across blocks too), NaN/Inf refused unless allowed (then counted), state codes valid.
class SampleValidator {
 public:
  SampleValidator(Layout layout, ReadOptions options) : layout_(layout), options_(options) {}
  /// Block row i is reported as row `row_offset + i` (CSV: file line; HDF5: sample index);
  /// `where.row` is ignored.
  void check(const SampleBlock& block, const Where& where, Index row_offset);
  [[nodiscard]] long long non_finite_count() const noexcept { return non_finite_; }
  [[nodiscard]] double last_t() const noexcept { return last_t_; }
  [[nodiscard]] Index rows_seen() const noexcept { return rows_; }

 private:
  Layout layout_;
  ReadOptions options_;
  double last_t_ = 0.0;
  Index rows_ = 0;
  long long non_finite_ = 0;
};

/// Whole-log consistency (every present channel has t.size() rows and dof columns, absent ones
/// 0 rows) and the SampleValidator and label checks. Throws InputError.
void validate(const JointLog& log, const ReadOptions& options, const Where& where);

}  // namespace dteach::log
