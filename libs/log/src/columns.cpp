// Column maps: parsing, validation, presets and matching a header (docs/formats.md "Column maps").
#include "dteach/log/columns.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <set>
#include <utility>

#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "dteach/core/yaml.hpp"

namespace dteach::log {

namespace detail {
/// The presets' YAML texts, generated from libs/log/presets/*.yaml at build time (presets.cpp).
struct PresetText {
  std::string_view name;
  std::string_view text;
};
std::span<const PresetText> preset_texts() noexcept;
}  // namespace detail

namespace {

constexpr std::string_view kJoint = "{j}";

std::string join(const std::vector<std::string>& v, std::string_view sep = ", ") {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : std::string(sep)) + s;
  return out;
}

/// '*' matches any run of characters (also none); everything else matches itself.
bool glob_match(std::string_view pattern, std::string_view name) noexcept {
  std::size_t p = 0, n = 0, star = std::string_view::npos, mark = 0;
  while (n < name.size()) {
    if (p < pattern.size() && pattern[p] == '*') {
      star = p++;
      mark = n;
    } else if (p < pattern.size() && pattern[p] == name[n]) {
      ++p;
      ++n;
    } else if (star != std::string_view::npos) {
      p = star + 1;
      n = ++mark;
    } else {
      return false;
    }
  }
  while (p < pattern.size() && pattern[p] == '*') ++p;
  return p == pattern.size();
}

/// The joint index in `name` for `pattern` ("state.q[{j}]" and "state.q[3]" -> 3); -1 when the
/// name does not match. Digits without a leading zero (but "0" itself), at most 4.
long joint_index(std::string_view pattern, std::string_view name) noexcept {
  const std::size_t at = pattern.find(kJoint);
  if (at == std::string_view::npos) return -1;
  const std::string_view prefix = pattern.substr(0, at);
  const std::string_view suffix = pattern.substr(at + kJoint.size());
  if (name.size() <= prefix.size() + suffix.size() || !name.starts_with(prefix) ||
      !name.ends_with(suffix)) {
    return -1;
  }
  const std::string_view digits =
      name.substr(prefix.size(), name.size() - prefix.size() - suffix.size());
  if (digits.size() > 4 || (digits.size() > 1 && digits.front() == '0')) return -1;
  long v = 0;
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (r.ec != std::errc() || r.ptr != digits.data() + digits.size()) return -1;
  return v;
}

std::optional<TimeUnit> parse_time_unit(std::string_view s) {
  for (TimeUnit u : {TimeUnit::s, TimeUnit::ms, TimeUnit::us, TimeUnit::ns}) {
    if (s == to_string(u)) return u;
  }
  return std::nullopt;
}

std::optional<AngleUnit> parse_angle_unit(std::string_view s) {
  if (s == "rad") return AngleUnit::rad;
  if (s == "deg") return AngleUnit::deg;
  return std::nullopt;
}

std::optional<TimeOrigin> parse_origin(std::string_view s) {
  for (TimeOrigin o : {TimeOrigin::automatic, TimeOrigin::keep, TimeOrigin::first}) {
    if (s == to_string(o)) return o;
  }
  return std::nullopt;
}

int parse_first_index(const YAML::Node& v, const std::string& origin, const std::string& path) {
  const std::uint64_t i = yaml::unsigned_integer(v, origin, path);
  if (i > 1) yaml::fail(origin, v, path, "expected 0 or 1 (the index of joint 1 in the names)");
  return static_cast<int>(i);
}

ChannelColumns parse_channel(const YAML::Node& v, int first_index, const std::string& origin,
                             const std::string& path) {
  ChannelColumns c;
  c.first_index = first_index;
  if (v.IsScalar()) {
    c.pattern = v.Scalar();
    return c;
  }
  static constexpr std::array<std::string_view, 3> kKeys{"pattern", "first_index", "sign"};
  yaml::only_keys(v, origin, path, kKeys);
  const auto pattern = yaml::find(v, "pattern", origin, path);
  if (!pattern) yaml::fail(origin, v, path, "expected a 'pattern:' (a column name with {j})");
  c.pattern = yaml::scalar(*pattern, origin, path + ".pattern", "a column name with {j}");
  if (const auto f = yaml::find(v, "first_index", origin, path)) {
    c.first_index = parse_first_index(*f, origin, path + ".first_index");
  }
  if (const auto s = yaml::find(v, "sign", origin, path)) {
    c.sign = yaml::number(*s, origin, path + ".sign");
    if (c.sign != 1.0 && c.sign != -1.0) yaml::fail(origin, *s, path + ".sign", "expected 1 or -1");
  }
  return c;
}

std::string flow_quote(std::string_view s) {
  std::string out = "'";
  for (char c : s) out += (c == '\'') ? std::string("''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string_view to_string(TimeUnit u) noexcept {
  switch (u) {
    case TimeUnit::s: return "s";
    case TimeUnit::ms: return "ms";
    case TimeUnit::us: return "us";
    case TimeUnit::ns: return "ns";
  }
  return "?";
}

std::string_view to_string(AngleUnit u) noexcept { return u == AngleUnit::rad ? "rad" : "deg"; }

std::string_view to_string(TimeOrigin o) noexcept {
  switch (o) {
    case TimeOrigin::automatic: return "auto";
    case TimeOrigin::keep: return "keep";
    case TimeOrigin::first: return "first";
  }
  return "?";
}

double seconds_per(TimeUnit u) noexcept {
  switch (u) {
    case TimeUnit::s: return 1.0;
    case TimeUnit::ms: return 1e-3;
    case TimeUnit::us: return 1e-6;
    case TimeUnit::ns: return 1e-9;
  }
  return 1.0;
}

void ColumnMap::validate() const {
  const Validator v("column map" + (name.empty() ? std::string() : " '" + name + "'"));
  if (time_column.empty()) v.fail("time", "''", "must name the time column");
  if (!channels[static_cast<int>(Channel::q)] || !channels[static_cast<int>(Channel::dq)]) {
    v.fail("q, dq", "both must be mapped (they are required in every log)");
  }
  if (!channels[static_cast<int>(Channel::tau_J)] && !channels[static_cast<int>(Channel::tau_ext)]) {
    v.fail("tau_J, tau_ext", "at least one torque channel must be mapped");
  }
  std::set<std::string> names{time_column};
  for (Channel c : kAllChannels) {
    const auto& ch = channels[static_cast<int>(c)];
    if (!ch) continue;
    const std::string field(channel_name(c));
    const std::size_t at = ch->pattern.find(kJoint);
    if (at == std::string::npos || ch->pattern.find(kJoint, at + 1) != std::string::npos) {
      v.fail(field, "'" + ch->pattern + "'", "must contain {j} exactly once (where the joint index is)");
    }
    if (ch->first_index != 0 && ch->first_index != 1) {
      v.fail(field + ".first_index", std::to_string(ch->first_index), "must be 0 or 1");
    }
    if (ch->sign != 1.0 && ch->sign != -1.0) v.fail(field + ".sign", ch->sign, "must be 1 or -1");
    if (!names.insert(ch->pattern).second) {
      v.fail(field, "'" + ch->pattern + "'", "is also used for another channel");
    }
  }
  if (!state_column.empty() && !names.insert(state_column).second) {
    v.fail("state", "'" + state_column + "'", "is also the time column");
  }
  if (state_column.empty() && !state_values.empty()) {
    v.fail("state.values", "need a state column");
  }
}

std::string ColumnMap::to_yaml() const {
  std::string o = "{time: {column: " + flow_quote(time_column) + ", unit: " +
                  std::string(to_string(time_unit)) + ", origin: " +
                  std::string(to_string(time_origin)) + "}, angles: " +
                  std::string(to_string(angle_unit));
  if (dof > 0) o += ", dof: " + std::to_string(dof);
  if (!robot.empty()) o += ", robot: " + flow_quote(robot);
  for (Channel c : kAllChannels) {
    const auto& ch = channels[static_cast<int>(c)];
    if (!ch) continue;
    o += ", " + std::string(channel_name(c)) + ": {pattern: " + flow_quote(ch->pattern) +
         ", first_index: " + std::to_string(ch->first_index) + ", sign: " +
         (ch->sign < 0 ? "-1" : "1") + "}";
  }
  if (!state_column.empty()) {
    o += ", state: {column: " + flow_quote(state_column);
    if (!state_values.empty()) {
      o += ", values: {";
      bool first = true;
      for (const auto& [k, s] : state_values) {
        o += (first ? "" : ", ") + flow_quote(k) + ": " + std::string(to_string(s));
        first = false;
      }
      o += "}";
    }
    o += "}";
  }
  if (!ignore.empty()) {
    o += ", ignore: [";
    for (std::size_t i = 0; i < ignore.size(); ++i) o += (i ? ", " : "") + flow_quote(ignore[i]);
    o += "]";
  }
  return o + "}";
}

ColumnMap parse_column_map(const YAML::Node& node, const std::string& origin,
                           const std::string& path) {
  static constexpr std::array<std::string_view, 13> kKeys{
      "time", "angles", "first_index", "q", "dq", "tau_J", "tau_ext", "tau_ext_true",
      "state", "ignore", "description", "dof", "robot"};
  yaml::only_keys(node, origin, path, kKeys);
  const auto at = [&](std::string_view key) { return path + "." + std::string(key); };
  ColumnMap m;
  int first_index = 1;
  if (const auto f = yaml::find(node, "first_index", origin, path)) {
    first_index = parse_first_index(*f, origin, at("first_index"));
  }
  if (const auto t = yaml::find(node, "time", origin, path)) {
    if (t->IsScalar()) {
      m.time_column = t->Scalar();
    } else {
      static constexpr std::array<std::string_view, 3> kTimeKeys{"column", "unit", "origin"};
      yaml::only_keys(*t, origin, at("time"), kTimeKeys);
      if (const auto c = yaml::find(*t, "column", origin, at("time"))) {
        m.time_column = yaml::scalar(*c, origin, at("time") + ".column", "a column name");
      }
      if (const auto u = yaml::find(*t, "unit", origin, at("time"))) {
        const auto unit = parse_time_unit(yaml::scalar(*u, origin, at("time") + ".unit"));
        if (!unit) yaml::fail(origin, *u, at("time") + ".unit", "expected s, ms, us or ns");
        m.time_unit = *unit;
      }
      if (const auto o = yaml::find(*t, "origin", origin, at("time"))) {
        const auto org = parse_origin(yaml::scalar(*o, origin, at("time") + ".origin"));
        if (!org) yaml::fail(origin, *o, at("time") + ".origin", "expected auto, keep or first");
        m.time_origin = *org;
      }
    }
  }
  if (const auto r = yaml::find(node, "robot", origin, path)) {
    m.robot = yaml::scalar(*r, origin, at("robot"), "a robot name");
  }
  if (const auto d = yaml::find(node, "dof", origin, path)) {
    const std::uint64_t n = yaml::unsigned_integer(*d, origin, at("dof"));
    if (n < 1 || n > static_cast<std::uint64_t>(kMaxJoints)) {
      yaml::fail(origin, *d, at("dof"), "expected 1.." + std::to_string(kMaxJoints) + " joints");
    }
    m.dof = static_cast<int>(n);
  }
  if (const auto a = yaml::find(node, "angles", origin, path)) {
    const auto unit = parse_angle_unit(yaml::scalar(*a, origin, at("angles")));
    if (!unit) yaml::fail(origin, *a, at("angles"), "expected rad or deg (the unit of q and dq)");
    m.angle_unit = *unit;
  }
  for (Channel c : kAllChannels) {
    const std::string key(channel_name(c));
    if (const auto v = yaml::find(node, key, origin, path)) {
      m.channels[static_cast<int>(c)] = parse_channel(*v, first_index, origin, at(key));
    }
  }
  if (const auto s = yaml::find(node, "state", origin, path)) {
    if (s->IsScalar()) {
      m.state_column = s->Scalar();
    } else {
      static constexpr std::array<std::string_view, 2> kStateKeys{"column", "values"};
      yaml::only_keys(*s, origin, at("state"), kStateKeys);
      const auto c = yaml::find(*s, "column", origin, at("state"));
      if (!c) yaml::fail(origin, *s, at("state"), "expected a 'column:'");
      m.state_column = yaml::scalar(*c, origin, at("state") + ".column", "a column name");
      if (const auto vals = yaml::find(*s, "values", origin, at("state"))) {
        for (const auto& [k, v] : yaml::entries(*vals, origin, at("state") + ".values")) {
          const std::string vp = at("state") + ".values." + k;
          const auto st = parse_behavior_state(yaml::scalar(v, origin, vp, "a behaviour state"));
          if (!st) yaml::fail(origin, v, vp, "expected a behaviour state name or code");
          m.state_values.emplace(k, *st);
        }
      }
    }
  }
  if (const auto ig = yaml::find(node, "ignore", origin, path)) {
    const auto list = yaml::items(*ig, origin, at("ignore"), "a list of column names ('*' wildcards)");
    for (std::size_t i = 0; i < list.size(); ++i) {
      m.ignore.push_back(
          yaml::scalar(list[i], origin, at("ignore") + "[" + std::to_string(i + 1) + "]", "a name"));
    }
  }
  try {
    m.validate();
  } catch (const ConfigError& e) {
    throw InputError(yaml::where(origin, node) + ": " + e.what());
  }
  return m;
}

std::span<const std::string_view> column_presets() noexcept {
  static const std::vector<std::string_view> names = [] {
    std::vector<std::string_view> v;
    for (const auto& p : detail::preset_texts()) v.push_back(p.name);
    return v;
  }();
  return names;
}

std::string_view column_preset_text(std::string_view name) noexcept {
  for (const auto& p : detail::preset_texts()) {
    if (p.name == name) return p.text;
  }
  return {};
}

std::optional<ColumnMap> column_preset(std::string_view name) {
  const std::string_view text = column_preset_text(name);
  if (text.empty()) return std::nullopt;
  const std::string origin = "column preset '" + std::string(name) + "'";
  const YAML::Node root = yaml::parse(text, origin);
  const auto sec = yaml::find(root, "columns", origin, "");
  if (!sec) yaml::fail(origin, root, "", "expected a top-level 'columns:' map");
  ColumnMap m = parse_column_map(*sec, origin, "columns");
  m.name = std::string(name);
  return m;
}

ColumnMap load_column_map(std::string_view spec) {
  if (auto preset = column_preset(spec)) return *preset;
  const std::filesystem::path file{std::string(spec)};
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    std::string known;
    for (std::string_view p : column_presets()) known += (known.empty() ? "" : ", ") + std::string(p);
    throw InputError("column map '" + display_value(spec) +
                     "': neither a preset (" + known + ") nor an existing file");
  }
  const std::string origin = "file '" + file.string() + "'";
  const YAML::Node root = yaml::parse(read_text_file(file, "column map"), origin);
  const auto sec = root.IsMap() ? yaml::find(root, "columns", origin, "") : std::nullopt;
  if (!sec) yaml::fail(origin, root, "", "expected a top-level 'columns:' map");
  ColumnMap m = parse_column_map(*sec, origin, "columns");
  m.name = file.string();
  return m;
}

namespace {

/// match_header; `hint`: name a better-fitting preset in the unknown-columns message (false when
/// suggest_preset itself tries the presets).
MappedHeader match(const ColumnMap& map, std::span<const std::string> names, const Where& where,
                   bool hint) {
  MappedHeader h;
  h.time_scale = seconds_per(map.time_unit);
  h.roles.resize(names.size());
  const double angle = map.angle_unit == AngleUnit::deg ? std::numbers::pi / 180.0 : 1.0;
  // [channel][joint] -> header cell + 1 (0 = none)
  std::array<std::vector<std::size_t>, kChannelCount> cell_of;
  std::size_t time_cell = 0, state_cell = 0;
  std::vector<std::string> unknown;
  const auto duplicate = [&](std::size_t first, std::size_t k) {
    Where w = where;
    w.column = display_value(names[k]);
    throw InputError(context_message(
        w, "duplicate column (header cells " + std::to_string(first) + " and " +
               std::to_string(k + 1) + ")"));
  };
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string& n = names[k];
    ColumnRole& r = h.roles[k];
    if (n == map.time_column) {
      if (time_cell) duplicate(time_cell, k);
      time_cell = k + 1;
      r.kind = ColumnRole::Kind::time;
      continue;
    }
    if (!map.state_column.empty() && n == map.state_column) {
      if (state_cell) duplicate(state_cell, k);
      state_cell = k + 1;
      r.kind = ColumnRole::Kind::state;
      continue;
    }
    bool mapped = false;
    for (Channel c : kAllChannels) {
      const auto& ch = map.channels[static_cast<int>(c)];
      if (!ch) continue;
      const long idx = joint_index(ch->pattern, n);
      if (idx < ch->first_index) continue;
      const long joint = idx - ch->first_index;
      if (map.dof > 0 && joint >= map.dof) break;  // a joint beyond the map's dof: ignored
      if (joint >= kMaxJoints) {
        Where w = where;
        w.column = display_value(n);
        throw InputError(context_message(w, "joint index " + std::to_string(idx) +
                                                " is beyond the maximum of " +
                                                std::to_string(kMaxJoints) + " joints"));
      }
      auto& v = cell_of[static_cast<int>(c)];
      if (v.size() <= static_cast<std::size_t>(joint)) v.resize(static_cast<std::size_t>(joint) + 1, 0);
      if (v[static_cast<std::size_t>(joint)]) duplicate(v[static_cast<std::size_t>(joint)], k);
      v[static_cast<std::size_t>(joint)] = k + 1;
      r.kind = ColumnRole::Kind::channel;
      r.channel = c;
      r.joint = static_cast<int>(joint);
      r.scale = ch->sign * ((c == Channel::q || c == Channel::dq) ? angle : 1.0);
      mapped = true;
      break;
    }
    if (mapped || r.kind == ColumnRole::Kind::channel) continue;
    if (map.dof > 0 && std::any_of(kAllChannels.begin(), kAllChannels.end(), [&](Channel c) {
          const auto& ch = map.channels[static_cast<int>(c)];
          return ch && joint_index(ch->pattern, n) >= ch->first_index + map.dof;
        })) {
      continue;  // ignored: beyond the map's dof
    }
    const bool ignored = std::any_of(map.ignore.begin(), map.ignore.end(),
                                     [&](const std::string& g) { return glob_match(g, n); });
    if (!ignored) unknown.push_back("'" + display_value(n, 40) + "'");
  }
  const std::string map_name = "column map '" + map.name + "'";
  if (!unknown.empty()) {
    const std::size_t shown = std::min<std::size_t>(unknown.size(), 12);
    std::vector<std::string> list(unknown.begin(), unknown.begin() + static_cast<long>(shown));
    std::string msg = std::to_string(unknown.size()) + " column" + (unknown.size() > 1 ? "s" : "") +
                      " the " + map_name + " neither maps nor ignores: " + join(list) +
                      (unknown.size() > shown ? ", ..." : "") +
                      " (add them to its 'ignore:' list or map them)";
    if (const auto p = hint ? suggest_preset(names) : std::nullopt; p && *p != map.name) msg += "; the file looks like the layout of the preset '" + *p + "'";
    throw InputError(context_message(where, msg));
  }
  if (!time_cell) {
    throw InputError(context_message(where, "no time column '" + display_value(map.time_column) +
                                                "' (the " + map_name + "'s time column)"));
  }
  if (!map.state_column.empty() && !state_cell) {
    throw InputError(context_message(where, "no state column '" +
                                                display_value(map.state_column) + "' (" +
                                                map_name + ")"));
  }
  int dof = 0;
  std::optional<Channel> first;
  for (Channel c : kAllChannels) {
    const auto& ch = map.channels[static_cast<int>(c)];
    h.layout.set_channel(c, false);
    if (!ch) continue;
    const auto& v = cell_of[static_cast<int>(c)];
    const std::string cn(channel_name(c));
    if (v.empty()) {
      throw InputError(context_message(
          where, "no column matches " + cn + "'s pattern '" + display_value(ch->pattern) +
                     "' of the " + map_name));
    }
    if (map.dof > 0 && static_cast<int>(v.size()) < map.dof) {
      throw InputError(context_message(
          where, cn + " has " + std::to_string(v.size()) + " joint columns but the " + map_name +
                     " takes dof = " + std::to_string(map.dof)));
    }
    for (std::size_t j = 0; j < v.size(); ++j) {
      if (!v[j]) {
        std::string missing = ch->pattern;
        missing.replace(missing.find(kJoint), kJoint.size(),
                        std::to_string(static_cast<int>(j) + ch->first_index));
        throw InputError(context_message(
            where, "missing column '" + display_value(missing) + "' (" + cn + " of joint " +
                       std::to_string(j + 1) + "; the file has " + cn + " up to joint " +
                       std::to_string(v.size()) + ")"));
      }
    }
    if (!first) {
      first = c;
      dof = static_cast<int>(v.size());
    } else if (static_cast<int>(v.size()) != dof) {
      throw InputError(context_message(
          where, std::string(channel_name(*first)) + " has " + std::to_string(dof) + " joints but " +
                     cn + " has " + std::to_string(v.size()) + "; every channel needs the same joint count"));
    }
    h.layout.set_channel(c, true);
  }
  h.layout.dof = dof;
  h.layout.has_state = state_cell != 0;
  return h;
}

}  // namespace

MappedHeader match_header(const ColumnMap& map, std::span<const std::string> names,
                          const Where& where) {
  return match(map, names, where, true);
}

std::optional<std::string> suggest_preset(std::span<const std::string> names) {
  std::optional<std::string> best;
  double best_score = 0.0;
  for (std::string_view p : column_presets()) {
    const ColumnMap m = *column_preset(p);
    try {
      (void)match(m, names, Where{}, false);
      return std::string(p);  // maps every column
    } catch (const InputError&) {
    }
    // Otherwise: the share of columns it maps or ignores, when it finds time, q and dq.
    bool time = false, q = false, dq = false;
    std::size_t known = 0;
    for (const std::string& n : names) {
      bool hit = n == m.time_column || n == m.state_column;
      time = time || n == m.time_column;
      for (Channel c : kAllChannels) {
        const auto& ch = m.channels[static_cast<int>(c)];
        if (ch && joint_index(ch->pattern, n) >= ch->first_index) {
          hit = true;
          q = q || c == Channel::q;
          dq = dq || c == Channel::dq;
        }
      }
      hit = hit || std::any_of(m.ignore.begin(), m.ignore.end(),
                               [&](const std::string& g) { return glob_match(g, n); });
      known += hit ? 1 : 0;
    }
    const double score = names.empty() ? 0.0 : static_cast<double>(known) / static_cast<double>(names.size());
    if (time && q && dq && score > best_score) {
      best_score = score;
      best = std::string(p);
    }
  }
  return best;
}

namespace {
bool parse_integer(std::string_view s, std::int64_t& v) noexcept {
  if (s.empty() || s.size() > 19) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}
bool parse_real(std::string_view s, double& v) noexcept {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  return !s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(v);
}
}  // namespace

bool TimeConverter::start(std::string_view first) noexcept {
  double v = 0.0;
  std::int64_t i = 0;
  integer_origin_ = parse_integer(first, i);
  if (!integer_origin_ && !parse_real(first, v)) return false;
  if (integer_origin_) v = static_cast<double>(i);
  subtract_ = origin_ == TimeOrigin::first ||
              (origin_ == TimeOrigin::automatic && v * seconds_per(unit_) > kEpochThresholdS);
  origin_int_ = i;
  origin_double_ = v;
  try {
    origin_cell_.assign(first);
  } catch (...) {
    return false;
  }
  return true;
}

bool TimeConverter::convert(std::string_view cell, double& t) const noexcept {
  const double scale = seconds_per(unit_);
  std::int64_t i = 0;
  if (integer_origin_ && parse_integer(cell, i)) {
    // Exact integer difference first; its double is exact up to 2^53 units (104 days in ns).
    std::int64_t d = i;
    if (subtract_ && __builtin_sub_overflow(i, origin_int_, &d)) return false;
    t = static_cast<double>(d) * scale;
    return true;
  }
  double v = 0.0;
  if (!parse_real(cell, v)) return false;
  t = (subtract_ ? v - origin_double_ : v) * scale;
  return std::isfinite(t);
}

std::string TimeConverter::origin_text() const {
  if (!subtract_) return {};
  return origin_cell_ + " " + std::string(to_string(unit_));
}

}  // namespace dteach::log
