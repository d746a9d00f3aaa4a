#pragma once
/// The one safe way every dteach loader reads YAML (calibrations, scenarios, generator options):
/// yaml-cpp's own accessors throw its exceptions ("bad conversion") on shapes the loaders did not
/// expect (a sequence as a key, a map where a number goes, several documents). These accessors
/// check the shape first and fail with an InputError naming the file, line and column, the key
/// path and what was expected, so a malformed file is the one-line error of exit 2. quoted() is
/// the one string quoting every YAML writer uses.
#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace dteach::yaml {

/// The document of `text`: a null node when there is none (empty, or comments only), several
/// `---` documents refused, parse errors located. `origin` starts every message (e.g. "file 'c.yaml'").
[[nodiscard]] YAML::Node parse(std::string_view text, const std::string& origin);

/// "<origin>, line L, column C" for `node` (the document start when it has no position).
[[nodiscard]] std::string where(const std::string& origin, const YAML::Node& node);

/// Throws InputError "<where(origin, node)>: <path>: <what>" (no path part when empty).
[[noreturn]] void fail(const std::string& origin, const YAML::Node& node, const std::string& path,
                       const std::string& what);

/// A validate() refusal `message` ("<owner><field>... = ...", as dteach::Validator words it)
/// thrown as InputError "<where>: <message>", located at the node of the field it names: the
/// last of `fields` whose name follows `owner` and is followed by ' ', '[' or ':'; `fallback`
/// (the section) when none is.
[[noreturn]] void fail_at_field(const std::string& origin, const std::string& message,
                                const std::string& owner,
                                std::span<const std::pair<std::string, YAML::Node>> fields,
                                const YAML::Node& fallback);

/// The entries of the map `node` in document order. Refuses a node that is not a map, a key that
/// is not a plain scalar (a list or map as a key), a merge key `<<` (dteach files do not use
/// them; silently ignoring one would drop its values) and a key given twice.
[[nodiscard]] std::vector<std::pair<std::string, YAML::Node>> entries(const YAML::Node& node,
                                                                      const std::string& origin,
                                                                      const std::string& path);

/// The value of `key` in the map `node` (checked as entries() does); nullopt when absent.
[[nodiscard]] std::optional<YAML::Node> find(const YAML::Node& node, const std::string& key,
                                             const std::string& origin, const std::string& path);

/// The scalar text of `node` (refuses a map, a list or null: "expected <what>").
[[nodiscard]] std::string scalar(const YAML::Node& node, const std::string& origin,
                                 const std::string& path, const std::string& what = "a scalar");
/// A finite decimal number (std::from_chars: exact and locale-free).
[[nodiscard]] double number(const YAML::Node& node, const std::string& origin,
                            const std::string& path);
/// An unsigned integer (digits only: "-1" is refused rather than wrapped).
[[nodiscard]] std::uint64_t unsigned_integer(const YAML::Node& node, const std::string& origin,
                                             const std::string& path);
/// The elements of the list `node` (refuses anything else).
[[nodiscard]] std::vector<YAML::Node> items(const YAML::Node& node, const std::string& origin,
                                            const std::string& path,
                                            const std::string& what = "a list");

/// A non-empty list of finite numbers (a per-joint list, for one); entry i is named
/// "<path>[i+1]" in messages, 1-based as joints are numbered. `what` describes the list
/// ("a list of per-joint thresholds [Nm]").
[[nodiscard]] std::vector<double> numbers(const YAML::Node& node, const std::string& origin,
                                          const std::string& path,
                                          const std::string& what = "a list of numbers");

/// Refuses the first key of the map `node` that is not in `known`:
/// "<path>.<key>: unknown key (expected a, b, c)".
void only_keys(const YAML::Node& node, const std::string& origin, const std::string& path,
               std::span<const std::string_view> known);

/// `text` as a double-quoted YAML scalar that parse() reads back to the same bytes, on one line:
/// '"' and '\\' escaped, \n \t \r by name, other control bytes as \xNN (a raw newline inside
/// double quotes would be folded into a space, silently changing a name, path or command).
[[nodiscard]] std::string quoted(std::string_view text);

}  // namespace dteach::yaml
