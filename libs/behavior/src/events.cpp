#include "dteach/behavior/events.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach::behavior {

std::string_view to_string(Trigger t) noexcept {
  switch (t) {
    case Trigger::start:
      return "start";
    case Trigger::double_tap:
      return "double_tap";
    case Trigger::tap_rejected:
      return "tap_rejected";
    case Trigger::no_teaching_force:
      return "no_teaching_force";
    case Trigger::segment_full:
      return "segment_full";
    case Trigger::reached_start:
      return "reached_start";
    case Trigger::collision:
      return "collision";
    case Trigger::stopped:
      return "stopped";
    case Trigger::estop_timeout:
      return "estop_timeout";
    case Trigger::request_clear:
      return "request_clear";
    case Trigger::external_force:
      return "external_force";
    case Trigger::force_released:
      return "force_released";
    case Trigger::end_of_trajectory:
      return "end_of_trajectory";
    case Trigger::session_end:
      return "session_end";
    case Trigger::non_finite_input:
      return "non_finite_input";
  }
  return "?";
}

namespace {

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  return format_fixed(v, digits);
}

std::string tap_numbers(const recognizer::Event& e) {
  std::string s = "joint " + std::to_string(e.joint + 1) + ", p1 " + fixed(e.p1, 2) + " Nm";
  if (std::isfinite(e.p2)) s += ", p2 " + fixed(e.p2, 2) + " Nm, t_v " + fixed(e.t_v, 2) + " s";
  return s;
}

std::string state_words(BehaviorState s) {
  switch (s) {
    case BehaviorState::closed:
      return "closed";
    case BehaviorState::locked:
      return "locked";
    case BehaviorState::force_free:
      return "force-free (recording)";
    case BehaviorState::compliant:
      return "compliant";
    case BehaviorState::tracking:
      return "trajectory tracking";
    case BehaviorState::back_to_start:
      return "back to starting point";
    case BehaviorState::via_point:
      return "spline interpolate and move";
    case BehaviorState::emergency_stop:
      return "emergency stop";
    case BehaviorState::done:
      return "stop";
  }
  return "?";
}

}  // namespace

std::string event_text(const Event& e) {
  const std::string jn = e.joint >= 0 ? std::to_string(e.joint + 1) : "";
  switch (e.trigger) {
    case Trigger::start:
      return "passively open";
    case Trigger::double_tap:
      return "double tap (" + tap_numbers(e.tap) + ")";
    case Trigger::tap_rejected:
      if (e.tap.recognized)
        return "double tap ignored: it began before this state was entered (t_start " +
               fixed(e.value, 3) + " s < " + fixed(e.threshold, 3) + " s; " + tap_numbers(e.tap) +
               ")";
      return "double-tap candidate rejected: " + std::string(recognizer::to_string(e.tap.reason)) +
             " (" + tap_numbers(e.tap) + ", int_v " + fixed(e.tap.int_v, 2) + " deg, int_f " +
             fixed(e.tap.int_f, 2) + " Nm s)";
    case Trigger::no_teaching_force:
      return "no teaching force for " + fixed(e.value, 2) +
             " s (||tau_ext|| <= " + fixed(e.threshold, 2) + " Nm)";
    case Trigger::segment_full:
      return "segment buffer full (" + std::to_string(e.point) + " points)";
    case Trigger::reached_start:
      return "reach starting point (|q - q_start| = " + fixed(1000 * e.value, 2) + " mrad)";
    case Trigger::collision:
      return "collision (|tau_ext_" + jn + "| = " + fixed(e.value, 2) + " Nm > " +
             fixed(e.threshold, 2) + " Nm)";
    case Trigger::stopped:
      return "velocities reduce to zero (||dq|| = " + fixed(e.value, 4) + " rad/s)";
    case Trigger::estop_timeout:
      return "e-stop did not stop within " + fixed(e.threshold, 2) + " s";
    case Trigger::request_clear:
      return "request to clear the obstacle (sound)";
    case Trigger::external_force:
      return "external forces (||tau_ext|| = " + fixed(e.value, 2) + " Nm > " +
             fixed(e.threshold, 2) + " Nm)";
    case Trigger::force_released:
      return "external forces diminish";
    case Trigger::end_of_trajectory:
      return "end of the trajectory (point " + std::to_string(e.point) + ")";
    case Trigger::session_end:
      return "end of input";
    case Trigger::non_finite_input:
      return "non-finite input (q, dq or tau_ext of joint " + jn + ")";
  }
  return "?";
}

std::string behavior_text(const Event& e) {
  switch (e.trigger) {
    case Trigger::external_force:
      return "yield (displacement proportional to force)";
    case Trigger::force_released:
      return "back to equilibrium position";
    case Trigger::tap_rejected:
      return "keep " + state_words(e.to);
    case Trigger::request_clear:
      return "wait for restart (double tap)";
    case Trigger::stopped:
      return "go to compliant state";
    case Trigger::double_tap:
      if (e.from == BehaviorState::compliant) return "restart: " + state_words(e.to);
      return state_words(e.to);
    default:
      break;
  }
  if (e.from == e.to) return state_words(e.to);
  std::string s = state_words(e.to);
  if (e.to == BehaviorState::locked && e.from == BehaviorState::force_free) {
    s += e.point > 0 ? ", trajectory saved (" + std::to_string(e.point) + " points)"
                     : ", segment too short: not saved";
  }
  return s;
}

std::string format_table(std::span<const Event> events) {
  std::size_t w = 5;
  for (const Event& e : events) w = std::max(w, event_text(e).size());
  std::string out;
  auto row = [&](const std::string& a, const std::string& b, const std::string& c) {
    std::string line = a;
    line.resize(10, ' ');
    std::string mid = b;
    mid.resize(w + 2, ' ');
    out += line + mid + c + "\n";
  };
  row("time [s]", "event", "behaviour");
  for (const Event& e : events) row(fixed(e.t, 3), event_text(e), behavior_text(e));
  return out;
}

namespace {

std::string num_or_empty(double v) { return std::isfinite(v) ? format_shortest(v) : std::string(); }

std::string csv_quote(const std::string& s) {
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace

std::string timeline_csv(std::span<const Event> events) {
  std::string out =
      "t,from,to,trigger,joint,value,threshold,point,tap_recognized,tap_reason,tap_joint,tap_t_p1,"
      "tap_p1,tap_t_p2,tap_p2,tap_t_v,tap_int_v,tap_int_f,event,behavior\n";
  for (const Event& e : events) {
    const bool tap = e.trigger == Trigger::double_tap || e.trigger == Trigger::tap_rejected;
    out += format_shortest(e.t) + "," + std::string(log::to_string(e.from)) + "," +
           std::string(log::to_string(e.to)) + "," + std::string(to_string(e.trigger)) + "," +
           (e.joint >= 0 ? std::to_string(e.joint + 1) : "") + "," + num_or_empty(e.value) + "," +
           num_or_empty(e.threshold) + "," + (e.point >= 0 ? std::to_string(e.point) : "") + ",";
    if (tap) {
      out += std::string(e.tap.recognized ? "1" : "0") + "," +
             std::string(recognizer::to_string(e.tap.reason)) + "," +
             std::to_string(e.tap.joint + 1) + "," + num_or_empty(e.tap.t_p1) + "," +
             num_or_empty(e.tap.p1) + "," + num_or_empty(e.tap.t_p2) + "," +
             num_or_empty(e.tap.p2) + "," + num_or_empty(e.tap.t_v) + "," +
             num_or_empty(e.tap.int_v) + "," + num_or_empty(e.tap.int_f) + ",";
    } else {
      out += ",,,,,,,,,,";
    }
    out += csv_quote(event_text(e)) + "," + csv_quote(behavior_text(e)) + "\n";
  }
  return out;
}

std::string timeline_json(std::span<const Event> events) {
  nlohmann::ordered_json arr = nlohmann::ordered_json::array();
  auto opt = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
  };
  for (const Event& e : events) {
    nlohmann::ordered_json j;
    j["t"] = e.t;
    j["from"] = std::string(log::to_string(e.from));
    j["to"] = std::string(log::to_string(e.to));
    j["trigger"] = std::string(to_string(e.trigger));
    j["joint"] = e.joint >= 0 ? nlohmann::ordered_json(e.joint + 1) : nlohmann::ordered_json();
    j["value"] = opt(e.value);
    j["threshold"] = opt(e.threshold);
    j["point"] = e.point >= 0 ? nlohmann::ordered_json(e.point) : nlohmann::ordered_json();
    if (e.trigger == Trigger::double_tap || e.trigger == Trigger::tap_rejected) {
      nlohmann::ordered_json t;
      t["recognized"] = e.tap.recognized;
      t["reason"] = std::string(recognizer::to_string(e.tap.reason));
      t["joint"] = e.tap.joint + 1;
      t["t_p1"] = opt(e.tap.t_p1);
      t["p1"] = opt(e.tap.p1);
      t["t_p2"] = opt(e.tap.t_p2);
      t["p2"] = opt(e.tap.p2);
      t["t_v"] = opt(e.tap.t_v);
      t["int_v"] = opt(e.tap.int_v);
      t["int_f"] = opt(e.tap.int_f);
      j["tap"] = t;
    }
    j["event"] = event_text(e);
    j["behavior"] = behavior_text(e);
    arr.push_back(j);
  }
  return arr.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

void write_timeline(const std::filesystem::path& target, std::span<const Event> events) {
  const std::string ext = lower_extension(target);
  if (ext == ".csv") {
    write_text_file_atomic(target, timeline_csv(events));
  } else if (ext == ".json") {
    write_text_file_atomic(target, timeline_json(events));
  } else {
    throw ConfigError("timeline output '" + target.string() + "': name a .csv or a .json file");
  }
}

std::string timeline_text(const std::filesystem::path& target, std::span<const Event> events) {
  const std::string ext = lower_extension(target);
  if (ext == ".csv") return timeline_csv(events);
  if (ext == ".json") return timeline_json(events);
  throw ConfigError("timeline output '" + target.string() + "': name a .csv or a .json file");
}

}  // namespace dteach::behavior
