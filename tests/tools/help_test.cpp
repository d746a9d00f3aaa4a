// `dteach <sub> --help` for every subcommand: an option several subcommands share has the same
// metavar in all of them (the table below), and defaults are shown one way (CLI11's `=VALUE`
// after the metavar, never "(default 20)" in the text). The subcommands are discovered from
// `dteach --help`, so a new one is checked without editing this file. README.md's command table
// names only options the --help lists, and every range option (LO,HI) of each row's command.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

/// Standard output of `dteach ARGS`; fails the test unless it exits 0.
std::string help_of(const std::string& args) {
  const std::string cmd = std::string(DTEACH_EXE) + " " + args + " 2>&1";
  std::FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) {
    ADD_FAILURE() << "cannot run " << cmd;
    return {};
  }
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = ::pclose(p);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd << ":\n" << out;
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(' ');
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(' ') - b + 1);
}

/// The lines of one section ("Options:", "Subcommands:") of a CLI11 help text.
std::vector<std::string> section(const std::string& help, const std::string& title) {
  std::vector<std::string> out;
  bool in = false;
  for (const std::string& l : lines_of(help)) {
    if (l == title) {
      in = true;
    } else if (in && (l.empty() || l[0] != ' ')) {
      break;
    } else if (in) {
      out.push_back(l);
    }
  }
  return out;
}

/// The subcommand names listed in a help text's "Subcommands:" section.
std::vector<std::string> subcommands_of(const std::string& help) {
  std::vector<std::string> names;
  for (const std::string& l : section(help, "Subcommands:")) {
    std::istringstream in(l);
    std::string name;
    in >> name;
    names.push_back(name);
  }
  return names;
}

struct Opt {
  /// The options column after the names: the metavar, then `=DEFAULT` when there is one ("S=20",
  /// "KEY=VALUE"); "" for a flag.
  std::string type;
  std::string description;
  /// Whether the column shows `metavar` (alone or with a default).
  [[nodiscard]] bool shows(const std::string& metavar) const {
    return type == metavar || type.rfind(metavar + "=", 0) == 0;
  }
};

/// Long option name -> its metavar, default and description, from a CLI11 2.1 help text: the
/// options column is 30 characters wide; a longer one puts the description on the next line.
std::map<std::string, Opt> options_of(const std::string& help) {
  constexpr std::size_t kColumn = 30;
  const std::vector<std::string> lines = section(help, "Options:");
  std::map<std::string, Opt> opts;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.rfind("  -", 0) != 0) continue;
    std::string column = l;
    std::string description;
    if (i + 1 < lines.size() && lines[i + 1].rfind(std::string(kColumn, ' '), 0) == 0) {
      description = trim(lines[i + 1]);
    } else if (l.size() > kColumn) {
      column = l.substr(0, kColumn);
      description = trim(l.substr(kColumn));
    }
    std::istringstream in(column);
    std::string names, type;
    in >> names >> type;
    const auto dashes = names.rfind("--");
    const std::string name = dashes == std::string::npos ? names : names.substr(dashes);
    Opt o;
    o.description = description;
    if (type != "REQUIRED" && type != "Needs:" && type != "Excludes:") o.type = type;
    opts[name] = o;
  }
  return opts;
}

/// Every leaf subcommand ("synth dataset") with its options.
std::map<std::string, std::map<std::string, Opt>> every_subcommand() {
  std::map<std::string, std::map<std::string, Opt>> all;
  std::vector<std::string> todo = subcommands_of(help_of("--help"));
  while (!todo.empty()) {
    const std::string sub = todo.back();
    todo.pop_back();
    const std::string help = help_of(sub + " --help");
    const std::vector<std::string> children = subcommands_of(help);
    if (children.empty()) {
      all[sub] = options_of(help);
    }
    for (const std::string& c : children) todo.push_back(sub + " " + c);
  }
  return all;
}

// One metavar per shared option: FILE is read, -o FILE / DIR is written, FILE|- may be standard
// output, N is a count, S / HZ seconds / hertz, NAME and LINK names; "" is a flag.
const std::map<std::string, std::string> kMetavar = {
    {"--output", "FILE"},   {"--json", "FILE|-"},   {"--csv", "FILE|-"},
    {"--params", "FILE"},   {"--set", "KEY=VALUE"}, {"--prior", "FILE"},
    {"--init", "FILE"},     {"--calibration", "FILE"}, {"--urdf", "FILE"},
    {"--base-link", "LINK"}, {"--tip-link", "LINK"}, {"--scenario", "FILE"},
    {"--trajectory", "FILE"}, {"--timeline", "FILE"}, {"--config", "FILE"},
    {"--seed", "N"},        {"--count", "N"},       {"--threads", "N|auto"},
    {"--duration", "S"},    {"--rate", "HZ"},       {"--host-hz", "HZ"},
    {"--name", "NAME"},     {"--log", "NAME"},      {"--log-name", "NAME"},
    {"--segment", "NAME"},  {"--help", ""},         {"--force", ""},
    {"--allow-nan", ""},    {"--full-report", ""},  {"--progress", ""},
    {"--quiet", ""},        {"--columns", "PRESET|FILE"}, {"--no-sanity", ""}, {"--holdout", "PATH"},
    {"--payload", "M,X,Y,Z|PRESET|FILE"}, {"--zero-offset", "none|start|standstill"},
    {"--teach-force", "NM"}, {"--second-ratio", "LO,HI"}, {"--realism", "none|panda|FILE"},
    {"--topic", "NAME"},    {"--time", "header|receive"},
    {"--compression", "none|deflate[:LEVEL]|lz4|zstd"},
};

// Where the same option means another thing, so its metavar differs on purpose.
const std::map<std::pair<std::string, std::string>, std::string> kOtherThing = {
    {{"teach", "--output"}, "DIR"},               // a directory of outputs
    {{"replay", "--output"}, "DIR"},
    {{"synth signals", "--output"}, "FILE|DIR/"},  // one file, or a CSV per log in DIR/
    {{"convert", "--output"}, "FILE|DIR/"},
    {{"replay", "--log"}, "FILE"},  // the recorded log to audit, not a log's name
};

TEST(Help, EverySubcommandIsFound) {
  const auto all = every_subcommand();
  // An independent list (README's command table): discovery must find at least these.
  for (const char* s : {"inspect", "convert", "recognize", "score", "estimate", "synth signals",
                        "synth scenario", "synth dataset", "synth excitation", "teach", "replay",
                        "tune", "identify"}) {
    EXPECT_TRUE(all.count(s)) << "`dteach --help` does not list " << s;
  }
  for (const auto& [sub, opts] : all) {
    EXPECT_TRUE(opts.count("--help")) << sub << ": no options parsed from its --help";
  }
}

TEST(Help, SharedOptionsHaveOneMetavar) {
  const auto all = every_subcommand();
  std::map<std::string, std::vector<std::string>> users;
  for (const auto& [sub, opts] : all) {
    for (const auto& [name, o] : opts) users[name].push_back(sub);
  }
  for (const auto& [name, subs] : users) {
    const auto expected = kMetavar.find(name);
    if (expected == kMetavar.end()) {
      EXPECT_EQ(subs.size(), 1U) << name << " is used by several subcommands but has no entry "
                                 << "in kMetavar: add the metavar they share";
      continue;
    }
    for (const std::string& sub : subs) {
      const auto other = kOtherThing.find({sub, name});
      const std::string want = other != kOtherThing.end() ? other->second : expected->second;
      const Opt& o = all.at(sub).at(name);
      EXPECT_TRUE(want.empty() ? o.type.empty() : o.shows(want))
          << "dteach " << sub << " --help: " << name << " shows '" << o.type << "', expected "
          << (want.empty() ? "a flag" : "'" + want + "'");
    }
  }
}

TEST(Help, DefaultsAreShownOneWay) {
  // A value in the text ("(default 20)", "default: 0.1", "(5)") instead of CLI11's `=VALUE`.
  const std::regex in_text(R"(\(default [^:]|default:? *[-+.0-9]|\([0-9][-+.0-9]*[,;)])");
  for (const auto& [sub, opts] : every_subcommand()) {
    for (const auto& [name, o] : opts) {
      EXPECT_FALSE(std::regex_search(o.description, in_text))
          << "dteach " << sub << " --help: " << name << " states a default in its text ('"
          << o.description << "'); show it with capture_default_str() or default_str()";
    }
  }
  // Spot checks that value defaults do appear, from the library's own defaults.
  const auto all = every_subcommand();
  EXPECT_EQ(all.at("synth dataset").at("--duration").type, "S=20");
  EXPECT_EQ(all.at("synth dataset").at("--threads").type, "N|auto=auto");
  EXPECT_EQ(all.at("synth dataset").at("--interval").type, "LO,HI=0.1,0.3");
  EXPECT_EQ(all.at("synth signals").at("--duration").type, "S=120");
  EXPECT_EQ(all.at("teach").at("--teach-force").type, "NM=0.1");
  EXPECT_EQ(all.at("replay").at("--collision-threshold").type, "NM=8,8,4,4,2,2,1");
  EXPECT_EQ(all.at("estimate").at("--gain").type, "K=50");
  EXPECT_EQ(all.at("score").at("--tol").type, "S=0.15");
}

/// README.md's command table: the subcommand of each row ("synth dataset") -> the long options
/// its usage column names (both usages where a row has two).
std::map<std::string, std::set<std::string>> readme_rows(
    const std::map<std::string, std::map<std::string, Opt>>& subs) {
  std::ifstream in(std::string(DTEACH_SOURCE_DIR) + "/README.md");
  EXPECT_TRUE(in) << "cannot read README.md";
  std::map<std::string, std::set<std::string>> rows;
  const std::regex option(R"(--[a-z0-9][-a-z0-9]*)");
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("| `dteach ", 0) != 0) continue;
    const std::string usage = l.substr(2, l.find(" | ") - 2);
    // The longest subcommand the usage starts with ("synth dataset", not "synth").
    std::string sub;
    for (const auto& [name, opts] : subs) {
      if (usage.rfind("`dteach " + name + " ", 0) == 0 && name.size() > sub.size()) sub = name;
    }
    if (sub.empty()) {
      ADD_FAILURE() << "README row names no subcommand: " << usage;
      continue;
    }
    std::set<std::string>& names = rows[sub];
    for (std::sregex_iterator m(usage.begin(), usage.end(), option), end; m != end; ++m) {
      names.insert(m->str());
    }
  }
  return rows;
}

TEST(Help, ReadmeTableAgreesWithHelp) {
  const auto all = every_subcommand();
  const auto rows = readme_rows(all);
  EXPECT_GE(rows.size(), 13U) << "README's command table was not found";
  for (const auto& [sub, names] : rows) {
    const auto& opts = all.at(sub);
    for (const std::string& n : names) {
      EXPECT_TRUE(opts.count(n)) << "README's `dteach " << sub << "` row names " << n
                                 << ", which `dteach " << sub << " --help` does not list";
    }
    // A range option is what a reader of the table looks for to vary a dataset or a tuning.
    for (const auto& [n, o] : opts) {
      if (!o.shows("LO,HI")) continue;
      EXPECT_TRUE(names.count(n)) << "README's `dteach " << sub << "` row lacks " << n << " "
                                  << o.type << " (listed by its --help)";
    }
  }
}

}  // namespace
