#pragma once
/// The ROS 2 message types a bag log is read from, decoded from CDR into sample rows:
/// sensor_msgs/msg/JointState (joints matched by name) and franka_msgs/msg/FrankaState as
/// franka_ros2 v0.1.x publishes it (fixed 7-joint arrays, docs/formats.md "ROS 2 bags").
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/log/log.hpp"

namespace dteach::log::detail::ros {

enum class MessageType { joint_state, franka_state };

inline constexpr std::string_view kJointStateType = "sensor_msgs/msg/JointState";
inline constexpr std::string_view kFrankaStateType = "franka_msgs/msg/FrankaState";
inline constexpr int kFrankaJoints = 7;

/// The decodable type of a ROS type name ("sensor_msgs/msg/JointState"; the ROS 1 style
/// "sensor_msgs/JointState" too); nullopt for any other type.
[[nodiscard]] std::optional<MessageType> message_type(std::string_view type_name) noexcept;
[[nodiscard]] std::string_view type_name(MessageType t) noexcept;

/// Compares a `ros2msg` schema (the .msg text, dependencies after "====" lines) with the fields
/// the decoder reads, in order: empty when they match, else what differs
/// ("field 3 is 'float32[] position', expected 'float64[] position'").
[[nodiscard]] std::string schema_mismatch(MessageType t, std::string_view schema_text);

/// One decoded message: the header stamp and the per-joint values in the expected joint order.
struct Row {
  std::int64_t stamp_ns = 0;  ///< header stamp [ns] (sec * 1e9 + nanosec)
  double* q = nullptr;        ///< dof values each; null = not wanted
  double* dq = nullptr;
  double* tau_J = nullptr;
  double* tau_ext = nullptr;
};

/// Decodes messages of one type into rows of `joint_names.size()` joints. Throws
/// cdr::CdrError for a payload that does not decode and InputError-free std::runtime_error
/// (`Mismatch`) for a decodable message that does not fit (missing joints, missing arrays).
class Decoder {
 public:
  Decoder(MessageType type, std::vector<std::string> joint_names);

  /// The channels the first message provides: q, dq and tau_J (JointState effort, or FrankaState
  /// tau_J) and, for FrankaState, tau_ext (tau_ext_hat_filtered). Throws like decode().
  [[nodiscard]] Layout layout_of(std::span<const std::uint8_t> first);
  /// Decodes one message into `row` (its non-null pointers get dof values each).
  void decode(std::span<const std::uint8_t> message, Row& row);

 private:
  void decode_joint_state(std::span<const std::uint8_t> message, Row& row, Layout* layout);
  void decode_franka_state(std::span<const std::uint8_t> message, Row& row);
  void map_names(const std::vector<std::string_view>& names);

  MessageType type_;
  std::vector<std::string> joints_;
  std::vector<std::string> names_;  ///< the JointState names the mapping was made for
  std::vector<std::size_t> index_;  ///< expected joint j -> position in the message arrays
  std::vector<double> scratch_;
  std::vector<std::string_view> name_views_;
  bool have_effort_ = true;
};

/// A message that decodes but does not fit the log (what the caller locates).
class Mismatch : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace dteach::log::detail::ros
