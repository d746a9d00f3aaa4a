#include "dteach/core/number.hpp"
#include "dteach/log/log.hpp"

#include <charconv>
#include <cmath>
#include <string>

namespace dteach::log {

bool is_motor_log(const Metadata& meta) noexcept {
  const auto it = meta.extra.find(kLogKindKey);
  return it != meta.extra.end() && it->second == kLogKindMotor;
}

std::string motor_log_name(std::string_view link_log) {
  return std::string(link_log) + kMotorLogSuffix;
}

namespace {
constexpr std::array<std::string_view, kBehaviorStateCount> kStateNames = {
    "closed",        "locked",    "force_free",     "compliant", "tracking",
    "back_to_start", "via_point", "emergency_stop", "done"};
constexpr std::array<std::string_view, kLabelKindCount> kKindNames = {
    "double_tap", "single_tap", "pseudo_double_tap", "push",
    "collision",  "teaching",   "release",           "noise"};
constexpr std::array<std::string_view, kChannelCount> kChannelNames = {"q", "dq", "tau_J",
                                                                       "tau_ext", "tau_ext_true"};
constexpr std::array<std::string_view, kChannelCount> kChannelUnits = {"rad", "rad/s", "Nm", "Nm",
                                                                       "Nm"};

std::string fmt(double v) {
  return format_shortest(v);
}
}  // namespace

std::string_view to_string(BehaviorState s) noexcept {
  const auto i = static_cast<int>(s);
  return (i >= 0 && i < kBehaviorStateCount) ? kStateNames[static_cast<size_t>(i)] : "invalid";
}

bool is_behavior_state_code(std::int64_t code) noexcept {
  return code >= 0 && code < kBehaviorStateCount;
}

std::optional<BehaviorState> parse_behavior_state(std::string_view text) noexcept {
  for (int i = 0; i < kBehaviorStateCount; ++i) {
    if (text == kStateNames[static_cast<size_t>(i)]) return static_cast<BehaviorState>(i);
  }
  std::int64_t code = 0;
  const auto* end = text.data() + text.size();
  auto res = std::from_chars(text.data(), end, code);
  if (!text.empty() && res.ec == std::errc() && res.ptr == end && is_behavior_state_code(code)) {
    return static_cast<BehaviorState>(code);
  }
  return std::nullopt;
}

std::string_view to_string(LabelKind k) noexcept {
  const auto i = static_cast<int>(k);
  return (i >= 0 && i < kLabelKindCount) ? kKindNames[static_cast<size_t>(i)] : "invalid";
}

bool is_label_kind_code(std::int64_t code) noexcept { return code >= 0 && code < kLabelKindCount; }

std::optional<LabelKind> parse_label_kind(std::string_view text) noexcept {
  for (int i = 0; i < kLabelKindCount; ++i) {
    if (text == kKindNames[static_cast<size_t>(i)]) return static_cast<LabelKind>(i);
  }
  return std::nullopt;
}

std::string_view channel_name(Channel c) noexcept { return kChannelNames[static_cast<size_t>(c)]; }
std::string_view channel_unit(Channel c) noexcept { return kChannelUnits[static_cast<size_t>(c)]; }

void SampleBlock::resize(const Layout& layout, Index rows) {
  t.resize(rows);
  for (Channel c : kAllChannels) {
    (*this)[c].resize(layout.has_channel(c) ? rows : 0, layout.has_channel(c) ? layout.dof : 0);
  }
  state.resize(layout.has_state ? rows : 0);
}

void validate_layout(const Layout& layout, const Metadata& meta, const Where& where) {
  if (layout.dof < 1 || layout.dof > kMaxJoints) {
    throw InputError(context_message(where, "joint count " + std::to_string(layout.dof) +
                                                " is outside 1.." + std::to_string(kMaxJoints)));
  }
  if (meta.dof != 0 && meta.dof != layout.dof) {
    throw InputError(context_message(where, "metadata says dof " + std::to_string(meta.dof) +
                                                " but the data has " + std::to_string(layout.dof) +
                                                " joints"));
  }
  if (!layout.has_channel(Channel::q) || !layout.has_channel(Channel::dq)) {
    throw InputError(context_message(where, "q and dq are required"));
  }
  if (!layout.has_channel(Channel::tau_J) && !layout.has_channel(Channel::tau_ext)) {
    throw InputError(context_message(where, "at least one of tau_J and tau_ext is required"));
  }
}

void validate_labels(std::span<const Label> labels, double t_first, double t_last, int dof,
                     const Where& where) {
  for (size_t i = 0; i < labels.size(); ++i) {
    const Label& l = labels[i];
    Where w = where;
    w.column = "labels";
    const std::string id = "label " + std::to_string(i + 1) + " (" +
                           std::string(to_string(l.kind)) + ", " + fmt(l.t_start) + ".." +
                           fmt(l.t_end) + ")";
    if (!is_label_kind_code(static_cast<std::int64_t>(l.kind))) {
      throw InputError(context_message(
          w, id + ": unknown label kind code " + std::to_string(static_cast<int>(l.kind))));
    }
    if (!std::isfinite(l.t_start) || !std::isfinite(l.t_end)) {
      throw InputError(context_message(w, id + ": t_start and t_end must be finite"));
    }
    if (l.t_end < l.t_start) {
      throw InputError(context_message(w, id + ": t_end < t_start"));
    }
    if (l.t_start < t_first || l.t_end > t_last) {
      throw InputError(context_message(
          w, id + ": outside the log's time range [" + fmt(t_first) + ", " + fmt(t_last) + "] s"));
    }
    if (l.joint < 0 || l.joint > dof) {
      throw InputError(context_message(w, id + ": joint " + std::to_string(l.joint) +
                                              " is outside 1.." + std::to_string(dof) +
                                              " (or empty)"));
    }
  }
}

void SampleValidator::check(const SampleBlock& block, const Where& where, Index row_offset) {
  auto at = [&](Index i, std::string_view column) {
    Where w = where;
    w.row = static_cast<long long>(row_offset + i);
    w.column = std::string(column);
    return w;
  };
  for (Index i = 0; i < block.rows(); ++i) {
    const double t = block.t[i];
    if (!std::isfinite(t)) throw InputError(context_message(at(i, "t"), "timestamp is not finite"));
    if (rows_ + i > 0 && !(t > last_t_)) {
      throw InputError(context_message(
          at(i, "t"), "timestamp " + fmt(t) + " s is not after the previous one (" + fmt(last_t_) +
                          " s); timestamps must be strictly increasing"));
    }
    last_t_ = t;
    for (Channel c : kAllChannels) {
      if (!layout_.has_channel(c)) continue;
      const auto row = block[c].row(i);
      for (Index j = 0; j < row.size(); ++j) {
        if (!std::isfinite(row[j])) {
          if (!options_.allow_nan) {
            throw InputError(context_message(
                at(i, std::string(channel_name(c)) + std::to_string(j + 1)),
                "value is " + fmt(row[j]) + " (NaN/Inf refused; pass --allow-nan to accept)"));
          }
          ++non_finite_;
        }
      }
    }
    if (layout_.has_state && !is_behavior_state_code(block.state[i])) {
      throw InputError(context_message(
          at(i, "state"),
          "state code " + std::to_string(block.state[i]) + " is not a known behaviour state"));
    }
  }
  rows_ += block.rows();
}

void validate(const JointLog& log, const ReadOptions& options, const Where& where) {
  validate_layout(log.layout, log.meta, where);
  const Index n = log.size();
  if (n == 0) throw InputError(context_message(where, "log has no samples"));
  for (Channel c : kAllChannels) {
    const auto& m = log.samples[c];
    const bool present = log.layout.has_channel(c);
    if (present && (m.rows() != n || m.cols() != log.layout.dof)) {
      throw InputError(
          context_message(where, std::string(channel_name(c)) + " is " + std::to_string(m.rows()) +
                                     "x" + std::to_string(m.cols()) + ", expected " +
                                     std::to_string(n) + "x" + std::to_string(log.layout.dof)));
    }
    if (!present && m.rows() != 0) {
      throw InputError(context_message(
          where, std::string(channel_name(c)) + " has data but the layout says it is absent"));
    }
  }
  if (log.layout.has_state && log.samples.state.size() != n) {
    throw InputError(context_message(where, "state has " +
                                                std::to_string(log.samples.state.size()) +
                                                " rows, expected " + std::to_string(n)));
  }
  SampleValidator v(log.layout, options);
  v.check(log.samples, where, 0);
  validate_labels(log.labels, log.t()[0], log.t()[n - 1], log.layout.dof, where);
}

}  // namespace dteach::log
