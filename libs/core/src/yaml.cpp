#include "dteach/core/yaml.hpp"

#include <yaml-cpp/eventhandler.h>

#include <charconv>
#include <cmath>
#include <sstream>
#include <unordered_set>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach::yaml {

namespace {
std::string located(const std::string& origin, const YAML::Mark& m) {
  // yaml-cpp marks are 0-based and -1 for nodes it made up (an empty document).
  const int line = m.line >= 0 ? m.line + 1 : 1;
  const int column = m.column >= 0 ? m.column + 1 : 1;
  return origin + ", line " + std::to_string(line) + ", column " + std::to_string(column);
}

const char* kind(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: return "a map";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Scalar: return "a scalar";
    case YAML::NodeType::Null: return "nothing (null)";
    case YAML::NodeType::Undefined: break;
  }
  return "nothing";
}
/// Where each document starts, nothing built. yaml-cpp 0.7's LoadAll never ends on some malformed
/// input: after a ',' outside any [] or {}, every HandleNextDocument returns another empty
/// document at the same place, and LoadAll keeps them all until memory runs out (upstream issue
/// 1040, fixed in yaml-cpp 0.8; found by fuzzing). Documents are therefore counted first, at most
/// three, and only a single one is loaded.
class DocumentStarts final : public YAML::EventHandler {
 public:
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t,
                const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                       YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t,
                  YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

template <class F>
auto yaml_call(const std::string& origin, F&& f) {
  try {
    return f();
  } catch (const YAML::Exception& e) {
    // yaml-cpp quotes the offending bytes (an unknown escape, a bad character): escape them.
    throw InputError(located(origin, e.mark) + ": not valid YAML: " + display_value(e.msg, 200));
  } catch (const std::exception& e) {
    // yaml-cpp reports a few input problems (e.g. too deep a nesting) as other exceptions.
    throw InputError(origin + ": not valid YAML: " + display_value(e.what()));
  }
}

}  // namespace

YAML::Node parse(std::string_view text, const std::string& origin) {
  // yaml-cpp builds the whole tree first, at ~200-300 bytes of memory per byte of text (a 40 MB
  // c1 list took 8 GB). A configuration is a few kB; the largest dteach writes are tuned
  // calibrations, whose provenance lists every log (~50 B each: 16 MiB holds 300 000), and a
  // split bag's metadata.yaml (~240 B a file).
  constexpr std::size_t kMaxBytes = std::size_t{16} << 20;
  if (text.size() > kMaxBytes) {
    throw InputError(origin + ": " + std::to_string(text.size()) +
                     " bytes of YAML; a configuration file is at most " +
                     std::to_string(kMaxBytes) + " bytes (16 MiB)");
  }
  const std::string copy(text);
  const std::vector<YAML::Mark> starts = yaml_call(origin, [&] {
    std::istringstream in(copy);
    YAML::Parser parser(in);
    DocumentStarts docs;
    // Three: a real document consumes at least one token, so two consecutive starts at one
    // place are the loop, whether it begins at the first document or after a valid one.
    while (docs.starts.size() < 3 && parser.HandleNextDocument(docs)) {
    }
    return docs.starts;
  });
  if (starts.empty()) return YAML::Node(YAML::NodeType::Null);  // no document: each loader decides
  for (std::size_t i = 1; i < starts.size(); ++i) {
    if (starts[i].pos == starts[i - 1].pos) {
      throw InputError(located(origin, starts[i]) +
                       ": not valid YAML: nothing here can start a value (a ',' outside [] or "
                       "{}?)");
    }
  }
  if (starts.size() > 1) {
    throw InputError(located(origin, starts[1]) + ": a second YAML document ('---'); " +
                     "expected one");
  }
  return yaml_call(origin, [&] { return YAML::Load(copy); });
}

std::string where(const std::string& origin, const YAML::Node& node) {
  return located(origin, node.Mark());
}

void fail(const std::string& origin, const YAML::Node& node, const std::string& path,
          const std::string& what) {
  // Keys come from the file: escaped and shortened like any other value quoted from it.
  throw InputError(where(origin, node) + ": " +
                   (path.empty() ? "" : display_value(path, 120) + ": ") + what);
}

void fail_at_field(const std::string& origin, const std::string& message, const std::string& owner,
                   std::span<const std::pair<std::string, YAML::Node>> fields,
                   const YAML::Node& fallback) {
  YAML::Node at = fallback;
  if (message.starts_with(owner)) {
    for (const auto& [field, node] : fields) {
      const std::size_t end = owner.size() + field.size();
      if (message.compare(owner.size(), field.size(), field) == 0 && message.size() > end &&
          (message[end] == ' ' || message[end] == '[' || message[end] == ':')) {
        at = node;
      }
    }
  }
  throw InputError(where(origin, at) + ": " + message);
}

std::vector<std::pair<std::string, YAML::Node>> entries(const YAML::Node& node,
                                                        const std::string& origin,
                                                        const std::string& path) {
  if (!node.IsMap()) fail(origin, node, path, std::string("expected a map, found ") + kind(node));
  std::vector<std::pair<std::string, YAML::Node>> out;
  std::unordered_set<std::string> keys;  // a linear scan per key was quadratic in the map's size
  for (const auto& kv : node) {
    const YAML::Node key = kv.first;
    if (!key.IsScalar()) {
      fail(origin, key, path, std::string("a key must be a plain name, found ") + kind(key));
    }
    const std::string k = key.Scalar();
    const std::string kp = path.empty() ? k : path + "." + k;
    if (k == "<<" && key.Tag() != "!") {
      fail(origin, key, kp, "merge keys are not supported; write the keys out");
    }
    if (!keys.insert(k).second) fail(origin, key, kp, "given twice");
    out.emplace_back(k, kv.second);
  }
  return out;
}

std::optional<YAML::Node> find(const YAML::Node& node, const std::string& key,
                               const std::string& origin, const std::string& path) {
  for (auto& [k, v] : entries(node, origin, path)) {
    if (k == key) return v;
  }
  return std::nullopt;
}

std::string scalar(const YAML::Node& node, const std::string& origin, const std::string& path,
                   const std::string& what) {
  if (!node.IsScalar()) fail(origin, node, path, "expected " + what + ", found " + kind(node));
  return node.Scalar();
}

double number(const YAML::Node& node, const std::string& origin, const std::string& path) {
  const std::string s = scalar(node, origin, path, "a number");
  const std::optional<double> v = parse_number(s);
  if (!v) fail(origin, node, path, "'" + display_value(s) + "' is not a number");
  if (!std::isfinite(*v))
    fail(origin, node, path, "'" + display_value(s) + "' is not a finite number");
  return *v;
}

std::uint64_t unsigned_integer(const YAML::Node& node, const std::string& origin,
                               const std::string& path) {
  const std::string s = scalar(node, origin, path, "an unsigned integer");
  std::uint64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    fail(origin, node, path, "'" + display_value(s) + "' is not an unsigned integer");
  }
  return v;
}

std::vector<YAML::Node> items(const YAML::Node& node, const std::string& origin,
                              const std::string& path, const std::string& what) {
  if (!node.IsSequence()) fail(origin, node, path, "expected " + what + ", found " + kind(node));
  std::vector<YAML::Node> out;
  out.reserve(node.size());
  for (const auto& v : node) out.push_back(v);
  return out;
}

std::vector<double> numbers(const YAML::Node& node, const std::string& origin,
                            const std::string& path, const std::string& what) {
  const std::vector<YAML::Node> list = items(node, origin, path, what);
  if (list.empty()) fail(origin, node, path, "expected " + what + ", found an empty list");
  std::vector<double> out;
  out.reserve(list.size());
  for (std::size_t i = 0; i < list.size(); ++i) {
    out.push_back(number(list[i], origin, path + "[" + std::to_string(i + 1) + "]"));
  }
  return out;
}

void only_keys(const YAML::Node& node, const std::string& origin, const std::string& path,
               std::span<const std::string_view> known) {
  for (const auto& [k, v] : entries(node, origin, path)) {
    bool ok = false;
    for (std::string_view name : known) ok = ok || name == k;
    if (ok) continue;
    std::string expected;
    for (std::string_view name : known) {
      expected += (expected.empty() ? "" : ", ") + std::string(name);
    }
    fail(origin, v, path.empty() ? k : path + "." + k, "unknown key (expected " + expected + ")");
  }
}

std::string quoted(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (c == '\r') {
      out += "\\r";
    } else if (u < 0x20 || u == 0x7f) {
      static constexpr char kHex[] = "0123456789abcdef";
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out + "\"";
}

}  // namespace dteach::yaml
