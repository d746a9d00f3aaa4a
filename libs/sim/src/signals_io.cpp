// Signal generator options as YAML: reading (located errors, unknown keys refused) and writing.
#include "dteach/sim/signals.hpp"

#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "signals_detail.hpp"

namespace dteach::sim {

using namespace detail;  // NOLINT(google-build-using-namespace): the files' private header

// ----------------------------------------------------------------------------------------- YAML

namespace {

std::string yaml_where(std::string_view origin, const YAML::Node& n) {
  return yaml::where(std::string(origin), n);
}

[[noreturn]] void yaml_fail(std::string_view origin, const YAML::Node& n, std::string_view key,
                            const std::string& what) {
  throw ConfigError(yaml_where(origin, n) + ": key '" + display_value(key) + "': " + what);
}

double yaml_double(std::string_view origin, std::string_view key, const YAML::Node& n) {
  if (!n.IsScalar()) yaml_fail(origin, n, key, "expected a number");
  const std::string& s = n.Scalar();
  std::string_view body = s;
  if (!body.empty() && body[0] == '+') body.remove_prefix(1);  // YAML's "+1.5"
  const std::optional<double> v = parse_number(body);
  if (!v) yaml_fail(origin, n, key, "expected a number, got '" + display_value(s) + "'");
  return *v;
}

template <typename Int>
Int yaml_int(std::string_view origin, std::string_view key, const YAML::Node& n) {
  if (!n.IsScalar()) yaml_fail(origin, n, key, "expected an integer");
  const std::string& s = n.Scalar();
  Int v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size()) {
    yaml_fail(origin, n, key, "expected an integer, got '" + display_value(s) + "'");
  }
  return v;
}

void yaml_set(std::string_view origin, std::string_view key, const YAML::Node& n, FieldPtr ptr) {
  struct V {
    std::string_view origin, key;
    const YAML::Node& n;
    void operator()(std::uint64_t* x) const { *x = yaml_int<std::uint64_t>(origin, key, n); }
    void operator()(int* x) const { *x = yaml_int<int>(origin, key, n); }
    void operator()(double* x) const { *x = yaml_double(origin, key, n); }
    void operator()(bool* x) const {
      if (n.IsScalar() && n.Scalar() == "true") {
        *x = true;
      } else if (n.IsScalar() && n.Scalar() == "false") {
        *x = false;
      } else {
        yaml_fail(origin, n, key, "expected true or false");
      }
    }
    void operator()(Range* x) const {
      if (!n.IsSequence() || n.size() != 2) yaml_fail(origin, n, key, "expected [lo, hi]");
      *x = Range{yaml_double(origin, key, n[0]), yaml_double(origin, key, n[1])};
    }
    void operator()(std::vector<double>* x) const {
      std::vector<double> v;
      if (n.IsSequence()) {
        for (const auto& e : n) v.push_back(yaml_double(origin, key, e));
      } else {
        v.push_back(yaml_double(origin, key, n));
      }
      *x = std::move(v);
    }
    void operator()(IntervalShape* x) const {
      if (n.IsScalar() && n.Scalar() == "uniform") {
        *x = IntervalShape::uniform;
      } else if (n.IsScalar() && n.Scalar() == "normal") {
        *x = IntervalShape::normal;
      } else {
        yaml_fail(origin, n, key, "expected uniform or normal");
      }
    }
  };
  std::visit(V{origin, key, n}, ptr);
}

void yaml_apply(std::string_view origin, const YAML::Node& map, const std::string& prefix,
                std::vector<Field>& table) {
  for (const auto& kv : yaml::entries(map, std::string(origin), prefix)) {
    std::string key = prefix;
    if (!key.empty()) key += '.';
    key += kv.first;
    auto exact =
        std::find_if(table.begin(), table.end(), [&](const Field& f) { return f.key == key; });
    if (exact != table.end()) {
      yaml_set(origin, key, kv.second, exact->ptr);
      continue;
    }
    const std::string group = key + ".";
    const bool is_group = std::any_of(table.begin(), table.end(), [&](const Field& f) {
      return f.key.size() > group.size() && f.key.compare(0, group.size(), group) == 0;
    });
    if (!is_group) yaml_fail(origin, kv.second, key, "unknown option");
    if (!kv.second.IsMap()) yaml_fail(origin, kv.second, key, "expected a map of options");
    yaml_apply(origin, kv.second, key, table);
  }
}

}  // namespace

SignalOptions options_from_yaml(std::string_view text, const SignalOptions& base,
                                std::string_view origin) {
  SignalOptions o = base;
  const YAML::Node root = yaml::parse(text, std::string(origin));
  if (root.IsNull()) return o;
  if (!root.IsMap()) yaml_fail(origin, root, "", "expected a map of options");
  auto table = field_table(o);
  yaml_apply(origin, root, "", table);
  return o;
}

SignalOptions load_options(const std::filesystem::path& file, const SignalOptions& base) {
  return options_from_yaml(read_text_file(file, "signal config file"), base,
                           "config '" + file.string() + "'");
}

std::string to_yaml(const SignalOptions& options, bool flow) {
  SignalOptions copy = options;
  SignalOptions defaults;
  const auto all = field_table(copy);
  const auto default_table = field_table(defaults);  // parallel to `all`
  // Later options at their defaults are left out (Field::omit_default).
  std::vector<Field> table;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (all[i].omit_default &&
        field_value_text(all[i].ptr) == field_value_text(default_table[i].ptr)) {
      continue;
    }
    table.push_back(all[i]);
  }
  std::string out;
  if (flow) {
    // Dotted keys keep the flow form flat and short; options_from_yaml reads both forms.
    out = "{";
    for (std::size_t i = 0; i < table.size(); ++i) {
      out += (i ? ", " : "") + std::string(table[i].key) + ": " + field_value_text(table[i].ptr);
    }
    return out + "}";
  }
  std::vector<std::string_view> open;  // groups of the previous key
  for (const auto& f : table) {
    std::vector<std::string_view> parts;
    std::string_view rest = f.key;
    for (auto dot = rest.find('.'); dot != std::string_view::npos; dot = rest.find('.')) {
      parts.push_back(rest.substr(0, dot));
      rest.remove_prefix(dot + 1);
    }
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    for (std::size_t d = common; d < parts.size(); ++d) {
      out += std::string(2 * d, ' ') + std::string(parts[d]) + ":\n";
    }
    out += std::string(2 * parts.size(), ' ') + std::string(rest) + ": " + field_value_text(f.ptr) +
           "\n";
    open = parts;
  }
  return out;
}


}  // namespace dteach::sim
