// Every YAML loader (recognizer, controller, model/calibration, payload file, scenario, signal
// options, realism profile) on malformed documents (tests/fuzz/corpus/yaml/regression, one file each: non-scalar
// keys, lists where maps go, maps where scalars go, aliases, merge keys, empty and multiple
// documents, duplicate keys, control bytes, out-of-range values): each is a dteach error naming
// the file and the line, never a yaml-cpp exception or another exception type (issue 12).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "dteach/controller/params_io.hpp"
#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/sim/realism.hpp"
#include "dteach/sim/scenario.hpp"
#include "dteach/sim/signals.hpp"

namespace dteach {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus =
    fs::path(DTEACH_SOURCE_DIR) / "tests" / "fuzz" / "corpus" / "yaml" / "regression";

struct Loader {
  std::string name;  ///< the corpus file prefix of the documents aimed at it
  std::function<void(const std::string& text, const std::string& file)> load;
};

const std::vector<Loader>& loaders() {
  static const std::vector<Loader> all = {
      {"recognizer",
       [](const std::string& t, const std::string& f) {
         (void)recognizer::parse_params(t, "file '" + f + "'");
       }},
      {"controller",
       [](const std::string& t, const std::string& f) {
         (void)controller::parse_params(t, "file '" + f + "'");
       }},
      {"model",
       [](const std::string& t, const std::string& f) {
         (void)model::parse_calibration(t, "file '" + f + "'");
       }},
      {"payload",
       [](const std::string& t, const std::string& f) {
         (void)model::parse_payload(t, "file '" + f + "'");
       }},
      {"scenario", [](const std::string& t, const std::string& f) { (void)sim::parse_scenario(t, f); }},
      {"signals",
       [](const std::string& t, const std::string& f) {
         (void)sim::options_from_yaml(t, {}, "config '" + f + "'");
       }},
      {"realism",
       [](const std::string& t, const std::string& f) {
         (void)sim::parse_realism(t, "file '" + f + "'");
       }},
  };
  return all;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

/// "" when `what` is a one-line message naming `file` and a line; else what is wrong with it.
std::string located_problem(const std::string& what, const std::string& file) {
  if (what.find(file) == std::string::npos) return "does not name the file";
  if (what.find(", line ") == std::string::npos) return "does not name the line";
  if (std::any_of(what.begin(), what.end(),
                  [](char c) { return static_cast<unsigned char>(c) < 0x20; })) {
    return "contains control bytes (not one readable line)";
  }
  return {};
}

TEST(YamlMalformed, CorpusHasEnoughShapesForEveryLoader) {
  ASSERT_TRUE(fs::is_directory(kCorpus)) << kCorpus;
  std::size_t files = 0;
  for (const auto& l : loaders()) {
    std::size_t mine = 0;
    for (const auto& e : fs::directory_iterator(kCorpus)) {
      if (e.path().filename().string().starts_with(l.name + "-")) ++mine;
    }
    EXPECT_GE(mine, 3u) << l.name;
    files += mine;
  }
  EXPECT_GE(files, 30u);
}

TEST(YamlMalformed, EveryLoaderGivesALocatedDteachError) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kCorpus)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& path : files) {
    const std::string text = slurp(path);
    const std::string file = path.filename().string();
    for (const auto& l : loaders()) {
      SCOPED_TRACE(file + " -> " + l.name + " loader");
      const bool aimed = file.starts_with(l.name + "-");
      try {
        l.load(text, file);
        // Another loader's document may be valid here; the one it is aimed at must refuse it.
        EXPECT_FALSE(aimed) << "accepted";
      } catch (const Error& e) {
        const std::string problem = located_problem(e.what(), file);
        EXPECT_TRUE(problem.empty()) << problem << ": " << e.what();
      } catch (const std::exception& e) {
        ADD_FAILURE() << "not a dteach error: " << e.what();
      } catch (...) {
        ADD_FAILURE() << "not a std::exception";
      }
    }
  }
}

TEST(YamlMalformed, TheIssueExampleNamesLineAndColumn) {
  try {
    (void)recognizer::parse_params("recognizer:\n  [a, b]: 1\n", "file 'p.yaml'");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "file 'p.yaml', line 2, column 3: recognizer: a key must be a plain name, found a list");
  }
}

TEST(YamlMalformed, AStrayCommaIsRefusedInsteadOfLoopingInYamlCpp) {
  // yaml-cpp 0.7's LoadAll returns endless empty documents for this (upstream issue 1040): the
  // documents are counted first, and one that starts where the previous one did is refused.
  try {
    (void)recognizer::parse_params(",\n", "file 'p.yaml'");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "file 'p.yaml', line 1, column 1: not valid YAML: nothing here can start a value "
              "(a ',' outside [] or {}?)");
  }
  // The same after a valid first document (the comma on line 2).
  try {
    (void)recognizer::parse_params("[1]\n,\n", "file 'r.yaml'");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "file 'r.yaml', line 2, column 1: not valid YAML: nothing here can start a value "
              "(a ',' outside [] or {}?)");
  }
  // Two real documents are still told apart from the loop, by where the second one starts.
  try {
    (void)recognizer::parse_params("recognizer:\n  a: 0.9\n---\nrecognizer: {}\n", "file 'q.yaml'");
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "file 'q.yaml', line 3, column 1: a second YAML document ('---'); expected one");
  }
}

TEST(YamlMalformed, DuplicateKeysAreRefusedInEverySection) {
  struct Doc {
    std::string loader, text, line;
  };
  const std::vector<Doc> docs = {
      {"recognizer", "recognizer:\n  t1: 0.1\n  t1: 0.2\n", "line 3"},
      {"controller", "controller:\n  estop_band: 1\n  estop_band: 1\n", "line 3"},
      {"model", "model:\n  robot: a\n  robot: a\n", "line 3"},
      {"scenario", "seed: 1\nseed: 1\n", "line 2"},
      {"signals", "seed: 1\nseed: 1\n", "line 2"},
  };
  for (const auto& [name, text, line] : docs) {
    const auto l = std::find_if(loaders().begin(), loaders().end(),
                                [&](const Loader& x) { return x.name == name; });
    ASSERT_NE(l, loaders().end());
    try {
      l->load(text, "d.yaml");
      ADD_FAILURE() << name << ": a duplicate key was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("given twice"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(line), std::string::npos)
          << name << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace dteach
