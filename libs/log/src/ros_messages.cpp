// Decoding of JointState and FrankaState CDR payloads into sample rows, and the check of a
// recorded schema against the field layout the decoder assumes.
#include "ros_messages.hpp"

#include <algorithm>
#include <array>
#include <utility>

#include "cdr.hpp"

namespace dteach::log::detail::ros {

namespace {

struct Field {
  std::string_view type;
  std::string_view name;
};

// sensor_msgs/msg/JointState, in declaration order.
constexpr std::array<Field, 5> kJointStateFields = {{{"std_msgs/Header", "header"},
                                                     {"string[]", "name"},
                                                     {"float64[]", "position"},
                                                     {"float64[]", "velocity"},
                                                     {"float64[]", "effort"}}};

// franka_msgs/msg/FrankaState of franka_ros2 v0.1.x (franka_msgs/msg/FrankaState.msg, flat
// float64 arrays), up to the last field the decoder reads; the rest is length-checked only.
constexpr std::array<Field, 26> kFrankaStateFields = {{{"std_msgs/Header", "header"},
                                                       {"float64[6]", "cartesian_collision"},
                                                       {"float64[6]", "cartesian_contact"},
                                                       {"float64[7]", "q"},
                                                       {"float64[7]", "q_d"},
                                                       {"float64[7]", "dq"},
                                                       {"float64[7]", "dq_d"},
                                                       {"float64[7]", "ddq_d"},
                                                       {"float64[7]", "theta"},
                                                       {"float64[7]", "dtheta"},
                                                       {"float64[7]", "tau_j"},
                                                       {"float64[7]", "dtau_j"},
                                                       {"float64[7]", "tau_j_d"},
                                                       {"float64[6]", "k_f_ext_hat_k"},
                                                       {"float64[2]", "elbow"},
                                                       {"float64[2]", "elbow_d"},
                                                       {"float64[2]", "elbow_c"},
                                                       {"float64[2]", "delbow_c"},
                                                       {"float64[2]", "ddelbow_c"},
                                                       {"float64[7]", "joint_collision"},
                                                       {"float64[7]", "joint_contact"},
                                                       {"float64[6]", "o_f_ext_hat_k"},
                                                       {"float64[6]", "o_dp_ee_d"},
                                                       {"float64[6]", "p_dp_ee_c"},
                                                       {"float64[6]", "o_ddp_ee_c"},
                                                       {"float64[7]", "tau_ext_hat_filtered"}}};
// After tau_ext_hat_filtered: m_ee, f_x_cee[3], i_ee[9], the same for load and total, seven 4x4
// transforms, time and control_command_success_rate, then uint8 robot_mode.
constexpr std::size_t kFrankaTailDoubles = 3 * (1 + 3 + 9) + 7 * 16 + 2;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// "Header", "std_msgs/msg/Header" -> "std_msgs/Header": the spellings a .msg file may use.
std::string normal_type(std::string_view t) {
  std::string s(t);
  if (const auto p = s.find("/msg/"); p != std::string::npos) s.erase(p, 4);
  if (s == "Header") s = "std_msgs/Header";
  return s;
}

/// The (type, name) fields of the first section of a .msg text: comments, blank lines and
/// constants (`type NAME=value`) skipped.
std::vector<std::pair<std::string, std::string>> msg_fields(std::string_view text) {
  std::vector<std::pair<std::string, std::string>> out;
  while (!text.empty()) {
    const std::size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view{} : text.substr(nl + 1);
    if (line.starts_with("====")) break;  // the dependencies' definitions follow
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    line = trim(line);
    if (line.empty()) continue;
    const std::size_t sp = line.find_first_of(" \t");
    if (sp == std::string_view::npos) {
      out.emplace_back(std::string(line), "");
      continue;
    }
    std::string_view rest = trim(line.substr(sp));
    const std::size_t end = rest.find_first_of(" \t=");
    if (end != std::string_view::npos && rest.substr(end).find('=') != std::string_view::npos &&
        trim(rest.substr(end)).front() == '=') {
      continue;  // a constant
    }
    out.emplace_back(normal_type(line.substr(0, sp)), std::string(rest.substr(0, end)));
  }
  return out;
}

}  // namespace

std::optional<MessageType> message_type(std::string_view t) noexcept {
  if (t == kJointStateType || t == "sensor_msgs/JointState") return MessageType::joint_state;
  if (t == kFrankaStateType || t == "franka_msgs/FrankaState") return MessageType::franka_state;
  return std::nullopt;
}

std::string_view type_name(MessageType t) noexcept {
  return t == MessageType::joint_state ? kJointStateType : kFrankaStateType;
}

std::string schema_mismatch(MessageType t, std::string_view schema_text) {
  const std::span<const Field> want =
      t == MessageType::joint_state ? std::span<const Field>(kJointStateFields)
                                    : std::span<const Field>(kFrankaStateFields);
  const auto have = msg_fields(schema_text);
  for (std::size_t i = 0; i < want.size(); ++i) {
    const std::string expected = std::string(want[i].type) + " " + std::string(want[i].name);
    if (i >= have.size()) {
      return "it has " + std::to_string(have.size()) + " fields, expected field " +
             std::to_string(i + 1) + " '" + expected + "'";
    }
    if (have[i].first != want[i].type || have[i].second != want[i].name) {
      return "field " + std::to_string(i + 1) + " is '" + have[i].first + " " + have[i].second +
             "', expected '" + expected + "'";
    }
  }
  return {};
}

Decoder::Decoder(MessageType type, std::vector<std::string> joint_names)
    : type_(type), joints_(std::move(joint_names)) {
  if (type_ == MessageType::franka_state && joints_.size() != kFrankaJoints) {
    throw Mismatch("FrankaState holds " + std::to_string(kFrankaJoints) +
                   " joints but the robot has " + std::to_string(joints_.size()));
  }
}

Layout Decoder::layout_of(std::span<const std::uint8_t> first) {
  Layout layout;
  layout.dof = static_cast<int>(joints_.size());
  layout.set_channel(Channel::tau_J, true);
  if (type_ == MessageType::franka_state) {
    layout.set_channel(Channel::tau_ext, true);
    Row row;
    decode_franka_state(first, row);
  } else {
    Row row;
    decode_joint_state(first, row, &layout);
  }
  return layout;
}

void Decoder::decode(std::span<const std::uint8_t> message, Row& row) {
  if (type_ == MessageType::franka_state) {
    decode_franka_state(message, row);
  } else {
    decode_joint_state(message, row, nullptr);
  }
}

namespace {
std::int64_t read_header(cdr::Reader& r) {
  const std::int32_t sec = r.i32();
  const std::uint32_t nsec = r.u32();
  (void)r.string();  // frame_id
  if (nsec >= 1000000000u) {
    throw Mismatch("header stamp nanosec " + std::to_string(nsec) + " is not below 1e9");
  }
  return static_cast<std::int64_t>(sec) * 1000000000 + nsec;
}
}  // namespace

void Decoder::map_names(const std::vector<std::string_view>& names) {
  index_.assign(joints_.size(), 0);
  std::string missing;
  std::size_t n_missing = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const auto it = std::find(names.begin(), names.end(), joints_[j]);
    if (it == names.end()) {
      missing += (n_missing++ ? ", " : "") + joints_[j];
      continue;
    }
    index_[j] = static_cast<std::size_t>(it - names.begin());
    // A name given twice has two values: taking the first would be a guess.
    if (const auto again = std::find(it + 1, names.end(), joints_[j]); again != names.end()) {
      throw Mismatch("JointState names give the robot's joint " + joints_[j] + " twice (entries " +
                     std::to_string(index_[j]) + " and " +
                     std::to_string(static_cast<std::size_t>(again - names.begin())) +
                     ", 0-based)");
    }
  }
  if (n_missing > 0) {
    std::string have;
    for (std::size_t k = 0; k < names.size() && k < 12; ++k) have += (k ? ", " : "") + std::string(names[k]);
    if (names.size() > 12) have += ", ...";
    throw Mismatch("JointState names lack the robot's joint" + std::string(n_missing > 1 ? "s " : " ") +
                   missing + " (the message names: " + (have.empty() ? "none" : have) + ")");
  }
  names_.assign(names.begin(), names.end());
}

void Decoder::decode_joint_state(std::span<const std::uint8_t> message, Row& row, Layout* layout) {
  cdr::Reader r(message);
  row.stamp_ns = read_header(r);
  const std::uint32_t n = r.sequence_length(5);  // a string takes >= 5 bytes
  name_views_.clear();
  for (std::uint32_t k = 0; k < n; ++k) name_views_.push_back(r.string());
  const bool same = name_views_.size() == names_.size() &&
                    std::equal(name_views_.begin(), name_views_.end(), names_.begin());
  if (!same) map_names(name_views_);

  std::array<double*, 3> out = {row.q, row.dq, row.tau_J};
  constexpr std::array<const char*, 3> kArrays = {"position", "velocity", "effort"};
  for (std::size_t a = 0; a < 3; ++a) {
    const std::uint32_t len = r.sequence_length(8);
    if (a == 2 && layout && len == 0) have_effort_ = false;
    const bool optional_empty = a == 2 && !have_effort_ && len == 0;
    if (len != n && !optional_empty) {
      throw Mismatch(std::string("JointState ") + kArrays[a] + " has " + std::to_string(len) +
                     " values for " + std::to_string(n) + " names" +
                     (a == 2 && !have_effort_ ? " (the first message had no effort)" : ""));
    }
    scratch_.resize(len);
    r.f64_array(scratch_);
    if (out[a] == nullptr || optional_empty) continue;
    for (std::size_t j = 0; j < joints_.size(); ++j) out[a][j] = scratch_[index_[j]];
  }
  if (layout && !have_effort_) {
    throw Mismatch("JointState has no effort values: a log needs joint torques (tau_J from effort)");
  }
}

void Decoder::decode_franka_state(std::span<const std::uint8_t> message, Row& row) {
  cdr::Reader r(message);
  row.stamp_ns = read_header(r);
  std::array<double, kFrankaJoints> buf{};
  auto take = [&](double* dst) {
    r.f64_array(buf);
    if (dst) std::copy(buf.begin(), buf.end(), dst);
  };
  r.skip_f64(12);       // cartesian_collision, cartesian_contact
  take(row.q);          // q
  r.skip_f64(7);        // q_d
  take(row.dq);         // dq
  r.skip_f64(7 * 4);    // dq_d, ddq_d, theta, dtheta
  take(row.tau_J);      // tau_j
  r.skip_f64(7 * 2 + 6 + 2 * 5 + 7 * 2 + 6 * 4);  // dtau_j .. o_ddp_ee_c
  take(row.tau_ext);    // tau_ext_hat_filtered
  r.skip_f64(kFrankaTailDoubles);
  (void)r.u8();  // robot_mode: the message is complete up to here
}

}  // namespace dteach::log::detail::ros
