#pragma once
/// Column maps: how the CSV logs people already have (libfranka's logToCSV, a franka_ros topic
/// exported with `rostopic echo -p`, a /joint_states export, a hand-written logger) become dteach
/// channels without a converter script. A map names the time column and its unit, the columns of
/// each channel as a pattern with the joint index ("state.q[{j}]", 0- or 1-based), the angle unit
/// of q and dq, an optional sign flip per channel, an optional state column with a value map,
/// and the extra columns to ignore. docs/formats.md "Column maps" is the reference.
#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "dteach/core/error.hpp"
#include "dteach/log/log.hpp"

namespace dteach::log {

/// Unit of a time column; converted to seconds.
enum class TimeUnit { s, ms, us, ns };
/// Unit of q and dq in the file; converted to rad and rad/s.
enum class AngleUnit { rad, deg };
/// Where t = 0 is: `keep` the file's times; `first` the first sample; `automatic` the first
/// sample when the times look absolute (first time > kEpochThresholdS), else the file's times.
enum class TimeOrigin { automatic, keep, first };

/// A first time above this [s] (11.6 days) is taken for an absolute (epoch) time: no recording
/// session of a robot lasts that long, and epoch times are ~1.7e9 s.
inline constexpr double kEpochThresholdS = 1e6;

[[nodiscard]] std::string_view to_string(TimeUnit u) noexcept;
[[nodiscard]] std::string_view to_string(AngleUnit u) noexcept;
[[nodiscard]] std::string_view to_string(TimeOrigin o) noexcept;
/// Seconds per unit (1e-3 for ms).
[[nodiscard]] double seconds_per(TimeUnit u) noexcept;

/// Where one channel's per-joint columns are.
struct ChannelColumns {
  std::string pattern;  ///< column name with "{j}" where the joint index goes ("state.q[{j}]")
  int first_index = 1;  ///< the index of joint 1 in the names: 0 or 1
  double sign = 1.0;    ///< +1, or -1 when the file's sign convention is the opposite of dteach's
};

/// A column map. Built by parse_column_map / load_column_map / column_preset; validate() checks it.
struct ColumnMap {
  std::string name;                  ///< preset name or file, for messages and metadata
  /// The robot such files come from ("panda" for libfranka's); the log's robot when the file
  /// names none, so the sanity checks know its limits. Empty = unknown.
  std::string robot;
  std::string time_column = "t";     ///< name of the time column
  TimeUnit time_unit = TimeUnit::s;  ///< its unit
  TimeOrigin time_origin = TimeOrigin::automatic;
  AngleUnit angle_unit = AngleUnit::rad;  ///< unit of q [rad|deg] and dq [rad/s|deg/s]
  /// Per channel (index: Channel), the columns; unset = not in the file.
  std::array<std::optional<ChannelColumns>, kChannelCount> channels;
  /// Joints to take: the first `dof` of every channel, the columns of further joints ignored
  /// (a /joint_states with the gripper's fingers); 0 = every joint the file has.
  int dof = 0;
  std::string state_column;  ///< name of the behaviour state column; empty = none
  /// Cell text -> state (e.g. libfranka robot_mode "3" -> force_free); empty: the cells hold
  /// dteach state names or codes, as in a native log.
  std::map<std::string, BehaviorState, std::less<>> state_values;
  /// Columns to skip, as names with '*' wildcards ("cmd.*"); cells of ignored columns are not read.
  std::vector<std::string> ignore;

  /// ConfigError naming the field: q and dq mapped, a torque channel mapped, every pattern with
  /// exactly one "{j}", first_index 0 or 1, sign +-1, no two roles for one name.
  void validate() const;
  /// The map as a one-line YAML flow mapping, for the metadata of converted logs (auditable:
  /// parse_column_map reads it back to the same map).
  [[nodiscard]] std::string to_yaml() const;
};

/// Parses a column map from the map node `node` (the `columns:` section of a map file or a
/// calibration). `origin` starts every message ("file 'm.yaml'"), `path` is the key path.
[[nodiscard]] ColumnMap parse_column_map(const YAML::Node& node, const std::string& origin,
                                         const std::string& path);
/// A preset name (column_presets()) or a YAML file whose top level has a `columns:` section.
/// InputError naming the file, or the unknown preset and the known ones.
[[nodiscard]] ColumnMap load_column_map(std::string_view spec);

/// The presets shipped with dteach, by name: libfranka, franka_ros, joint_states.
[[nodiscard]] std::span<const std::string_view> column_presets() noexcept;
/// The preset `name`; nullopt when there is none.
[[nodiscard]] std::optional<ColumnMap> column_preset(std::string_view name);
/// The YAML text of a preset (as shipped in libs/log/presets/), empty when there is none.
[[nodiscard]] std::string_view column_preset_text(std::string_view name) noexcept;

/// What one header cell of a mapped file becomes.
struct ColumnRole {
  enum class Kind { time, channel, state, ignored } kind = Kind::ignored;
  Channel channel = Channel::q;
  int joint = 0;       ///< 0-based
  double scale = 1.0;  ///< value in dteach units = scale * cell value (sign and angle unit)
};

/// A header matched against a map.
struct MappedHeader {
  std::vector<ColumnRole> roles;  ///< one per header cell
  Layout layout;                  ///< channels, dof and state column of the log
  double time_scale = 1.0;        ///< seconds per time unit
};

/// Matches the header cells `names` against `map`. One InputError (with `where`) listing every
/// column the map neither maps nor ignores, or naming a mapped channel without columns, a gap in
/// a channel's joints, channels with different joint counts, a duplicate column.
[[nodiscard]] MappedHeader match_header(const ColumnMap& map, std::span<const std::string> names,
                                        const Where& where);

/// The preset that maps every column of `names` (the best when several do), else the preset
/// that recognizes time, q and dq and most of the columns; nullopt when none recognizes the
/// file. For "use --columns <preset>" hints on a header that is not dteach's.
[[nodiscard]] std::optional<std::string> suggest_preset(std::span<const std::string> names);

/// Converts one time cell to seconds relative to the origin. Integers (up to 18 digits) are kept
/// exact until the origin is subtracted, so nanosecond epoch stamps (1.7e18 ns, beyond double's
/// 2^53) lose nothing. Returns false for a cell that is not a finite number.
class TimeConverter {
 public:
  TimeConverter(TimeUnit unit, TimeOrigin origin) noexcept : unit_(unit), origin_(origin) {}
  /// Sets the origin from the first row's cell; false when it is not a number.
  bool start(std::string_view first_cell) noexcept;
  /// t [s] of `cell`; false when it is not a finite number.
  bool convert(std::string_view cell, double& t) const noexcept;
  /// The origin as text with its unit ("1702800000123456789 ns"), empty when none is subtracted.
  [[nodiscard]] std::string origin_text() const;

 private:
  TimeUnit unit_;
  TimeOrigin origin_;
  bool subtract_ = false;
  bool integer_origin_ = false;
  std::int64_t origin_int_ = 0;
  double origin_double_ = 0.0;
  std::string origin_cell_;
};

/// Metadata keys a mapped read adds to the log's `extra` (kept through conversions).
inline constexpr const char* kColumnMapKey = "dteach_columns";
inline constexpr const char* kTimeOriginKey = "dteach_time_origin";

}  // namespace dteach::log
