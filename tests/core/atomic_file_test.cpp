#include "dteach/core/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <fstream>
#include <sstream>

#include "dteach/core/error.hpp"

namespace dteach {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dteach_atomic_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  static std::string slurp(const fs::path& p) {
    std::ifstream f(p);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
  }
  static size_t entries(const fs::path& d) {
    return static_cast<size_t>(std::distance(fs::directory_iterator(d), fs::directory_iterator()));
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, WritesWholeFileAndLeavesNoTemp) {
  write_text_file_atomic(dir_ / "out.txt", "hello\n");
  EXPECT_EQ(slurp(dir_ / "out.txt"), "hello\n");
  EXPECT_EQ(entries(dir_), 1u);
}

TEST_F(AtomicFileTest, ReplacesExistingTargetOnlyOnCommit) {
  write_text_file_atomic(dir_ / "out.txt", "old");
  {
    AtomicOutput out(dir_ / "out.txt");
    std::ofstream(out.temp_path()) << "new";
    EXPECT_EQ(slurp(dir_ / "out.txt"), "old");  // not visible before commit
    out.commit();
  }
  EXPECT_EQ(slurp(dir_ / "out.txt"), "new");
  EXPECT_EQ(entries(dir_), 1u);
}

TEST_F(AtomicFileTest, AbandonedOutputLeavesNothing) {
  {
    AtomicOutput out(dir_ / "never.txt");
    std::ofstream(out.temp_path()) << "partial";
    EXPECT_TRUE(fs::exists(out.temp_path()));
  }
  EXPECT_FALSE(fs::exists(dir_ / "never.txt"));
  EXPECT_EQ(entries(dir_), 0u);
}

TEST_F(AtomicFileTest, CommitIntoMissingDirectoryThrowsIoError) {
  AtomicOutput out(dir_ / "no" / "such" / "dir.txt");
  EXPECT_THROW(out.commit(), IoError);
}

/// The message of the IoError `f` throws; fails the test when it throws none.
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an IoError";
  return {};
}

TEST_F(AtomicFileTest, RuleRefusesAnInputByIdentityNotSpelling) {
  write_text_file_atomic(dir_ / "in.csv", "x");
  OutputRule rule(true);  // --force never lets an output replace an input
  rule.add_inputs({dir_ / "other.csv", dir_ / "in.csv"});
  EXPECT_NE(refusal([&] { rule.add_output(dir_ / "in.csv"); }).find("refusing to overwrite an input"),
            std::string::npos);
  // Another spelling, a symlink and a hard link are all the same file.
  EXPECT_NE(refusal([&] { rule.add_output(dir_ / "." / "in.csv"); }).find("in.csv"),
            std::string::npos);
  fs::create_symlink(dir_ / "in.csv", dir_ / "link.h5");
  EXPECT_FALSE(refusal([&] { rule.add_output(dir_ / "link.h5"); }).empty());
  fs::create_hard_link(dir_ / "in.csv", dir_ / "hard.json");
  EXPECT_FALSE(refusal([&] { rule.add_output(dir_ / "hard.json"); }).empty());
  EXPECT_NO_THROW(rule.add_output(dir_ / "out.h5"));
}

TEST_F(AtomicFileTest, RuleRefusesAnInputThatDoesNotExistYet) {
  // A labels sidecar is read whenever it exists, so creating one gives the log labels.
  OutputRule rule(false);
  rule.add_input(dir_ / "run.labels.csv");
  const std::string msg = refusal([&] { rule.add_output(dir_ / "sub" / ".." / "run.labels.csv"); });
  EXPECT_NE(msg.find("refusing to overwrite an input"), std::string::npos) << msg;
}

TEST_F(AtomicFileTest, RuleRefusesTwoOutputsOnOnePath) {
  OutputRule rule(true);
  rule.add_output(dir_ / "e.out", "--json");
  const std::string msg = refusal([&] { rule.add_output(dir_ / "./e.out", "--csv"); });
  EXPECT_NE(msg.find("--json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--csv"), std::string::npos) << msg;
  rule.add_output("-", "--csv");
  const std::string twice = refusal([&] { rule.add_output("-", "--json"); });
  EXPECT_NE(twice.find("standard output"), std::string::npos) << twice;
}

TEST_F(AtomicFileTest, RuleRefusesAnExistingOutputUnlessForced) {
  const auto target = dir_ / "out.h5";
  EXPECT_NO_THROW(OutputRule(false).add_output(target));
  write_text_file_atomic(target, "x");
  EXPECT_NE(refusal([&] { OutputRule(false).add_output(target); }).find("--force"),
            std::string::npos);
  EXPECT_NO_THROW(OutputRule(true).add_output(target));
  // A directory is never a file output.
  EXPECT_NE(refusal([&] { OutputRule(true).add_output(dir_); }).find("directory"),
            std::string::npos);
}

TEST_F(AtomicFileTest, RuleRefusesLinksAndSpecialFilesEvenWhenForced) {
  // The rename at commit would replace the link or the FIFO itself with a regular file (and
  // `-o /dev/null --force`, run as root, /dev/null).
  const auto real = dir_ / "real.h5";
  write_text_file_atomic(real, "x");
  fs::create_symlink(real, dir_ / "link.h5");
  EXPECT_NE(refusal([&] { OutputRule(true).add_output(dir_ / "link.h5", "-o"); })
                .find("-o output '" + (dir_ / "link.h5").string() + "' is a symbolic link to '" +
                      real.string() + "'"),
            std::string::npos);
  fs::create_symlink(dir_ / "nowhere.h5", dir_ / "dangling.h5");
  EXPECT_NE(
      refusal([&] { OutputRule(true).add_output(dir_ / "dangling.h5"); }).find("symbolic link"),
      std::string::npos);
  ASSERT_EQ(::mkfifo((dir_ / "fifo.h5").c_str(), 0600), 0);
  EXPECT_NE(refusal([&] {
              OutputRule(true).add_output(dir_ / "fifo.h5");
            }).find("is not a regular file (a device, FIFO or socket)"),
            std::string::npos);
  EXPECT_NE(refusal([&] { OutputRule(true).add_output("/dev/null"); }).find("not a regular file"),
            std::string::npos);
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.h5"));
  EXPECT_EQ(slurp(real), "x");
}

TEST_F(AtomicFileTest, TemporaryKeepsTheExtensionLast) {
  AtomicOutput out(dir_ / "run.csv");
  EXPECT_EQ(out.temp_path().extension(), ".csv");
  EXPECT_EQ(out.temp_path().parent_path(), dir_);
  EXPECT_NE(out.temp_path().filename(), "run.csv");
}

// Whether the temporary was written is decided at commit(), so one already there when it is
// adopted is renamed too, and removed with the set when that fails.
TEST_F(AtomicFileTest, TemporaryWrittenBeforeItIsAdopted) {
  {
    OutputSet outs;
    write_text_file_atomic(dir_ / "written.tmp", "w");
    outs.adopt_if_written(dir_ / "written.tmp", dir_ / "final.txt");
    EXPECT_FALSE(fs::exists(dir_ / "final.txt"));
    outs.commit();
  }
  EXPECT_EQ(slurp(dir_ / "final.txt"), "w");
  EXPECT_EQ(entries(dir_), 1u);
  {
    OutputSet outs;  // not committed: the adopted temporary goes too
    write_text_file_atomic(dir_ / "again.tmp", "a");
    outs.adopt_if_written(dir_ / "again.tmp", dir_ / "final.txt");
  }
  EXPECT_EQ(slurp(dir_ / "final.txt"), "w");
  EXPECT_EQ(entries(dir_), 1u);
}

// A file a writer may create beside its temporary (a CSV log's labels sidecar) is in the set
// before it exists: renamed when written, the old target removed when not, gone on failure.
TEST_F(AtomicFileTest, TemporaryAdoptedBeforeItIsWritten) {
  write_text_file_atomic(dir_ / "side.txt", "old");
  {
    OutputSet outs;
    outs.adopt_if_written(dir_ / "side.tmp", dir_ / "side.txt");
    write_text_file_atomic(dir_ / "side.tmp", "new");
    EXPECT_EQ(slurp(dir_ / "side.txt"), "old");  // not before commit
    outs.commit();
  }
  EXPECT_EQ(slurp(dir_ / "side.txt"), "new");
  EXPECT_EQ(entries(dir_), 1u);
  {
    OutputSet outs;  // not committed: what the writer made goes
    outs.adopt_if_written(dir_ / "side.tmp", dir_ / "side.txt");
    write_text_file_atomic(dir_ / "side.tmp", "lost");
  }
  EXPECT_EQ(slurp(dir_ / "side.txt"), "new");
  EXPECT_EQ(entries(dir_), 1u);
  {
    OutputSet outs;  // never written: the old target describes another run and goes at commit
    outs.adopt_if_written(dir_ / "side.tmp", dir_ / "side.txt");
    write_text_file_atomic(outs.add(dir_ / "main.txt"), "m");
    outs.commit();
  }
  EXPECT_FALSE(fs::exists(dir_ / "side.txt"));
  EXPECT_EQ(slurp(dir_ / "main.txt"), "m");
  EXPECT_EQ(entries(dir_), 1u);
}

}  // namespace
}  // namespace dteach

namespace dteach {
namespace {

TEST(OutputPaths, LowerExtension) {
  EXPECT_EQ(lower_extension("a/B.H5"), ".h5");
  EXPECT_EQ(lower_extension("run.labels.CSV"), ".csv");
  EXPECT_EQ(lower_extension("noext"), "");
}

TEST(OutputSet, AllOrNothingAndStaleTargetsRemoved) {
  const fs::path dir =
      fs::temp_directory_path() /
      ("dteach_outputset_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed())) /
      "run";
  fs::remove_all(dir.parent_path());
  {
    // Written but not committed (an error on the way): nothing, not even the new directory.
    OutputSet outs(dir);
    write_text_file_atomic(outs.add(dir / "a.txt"), "a");
    ASSERT_TRUE(fs::is_directory(dir));
  }
  EXPECT_FALSE(fs::exists(dir));
  fs::create_directories(dir);
  write_text_file_atomic(dir / "old.h5", "stale");
  {
    OutputSet outs(dir);
    write_text_file_atomic(outs.add(dir / "a.txt"), "a");
    write_text_file_atomic(outs.add(dir / "b.csv"), "b");
    outs.remove_stale(dir / "old.h5");
    EXPECT_FALSE(fs::exists(dir / "a.txt"));  // not before commit
    outs.commit();
  }
  EXPECT_TRUE(fs::exists(dir / "a.txt"));
  EXPECT_TRUE(fs::exists(dir / "b.csv"));
  EXPECT_FALSE(fs::exists(dir / "old.h5"));
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 2u);  // no temporaries left
  {
    // A member never written: commit refuses and renames none of them.
    OutputSet outs(dir);
    write_text_file_atomic(outs.add(dir / "c.txt"), "c");
    (void)outs.add(dir / "d.txt");
    EXPECT_THROW(outs.commit(), IoError);
  }
  EXPECT_FALSE(fs::exists(dir / "c.txt"));
  fs::remove_all(dir.parent_path());
}

// The message of `rethrow_for_target(Error of type E with text m, temp, target)` and its type.
template <class E>
std::string rethrown(const std::string& m, const fs::path& temp, const fs::path& target,
                     std::span<const std::pair<fs::path, fs::path>> also = {}) {
  try {
    rethrow_for_target(E(m), temp, target, also);
  } catch (const E& e) {
    return e.what();
  } catch (...) {
    ADD_FAILURE() << "rethrown with another type";
  }
  return {};
}

TEST(RethrowForTarget, NamesTheOutputForEveryTemporaryAWriterMakes) {
  // The names AtomicOutput gives (".<stem>.tmp-PID-N<ext>"): an OutputSet's temporary of
  // out/run.h5, and the writer's own temporary beside that one (a temporary of the temporary).
  const fs::path target = "out/run.h5";
  const fs::path temp = "out/.run.tmp-12-345.h5";
  EXPECT_EQ(rethrown<IoError>("file 'out/.run.tmp-12-345.h5': disk full", temp, target),
            "file 'out/run.h5': disk full");
  EXPECT_EQ(
      rethrown<InputError>("in 'out/..run.tmp-12-345.tmp-12-678.h5' and 'out/.run.tmp-12-345.h5'",
                           temp, target),
      "in 'out/run.h5' and 'out/run.h5'");
  // A writer given the target itself makes its own temporary beside it.
  EXPECT_EQ(rethrown<ConfigError>("cannot write 'out/.run.tmp-9-1.h5'", target, target),
            "cannot write 'out/run.h5'");
  // A CSV log's labels sidecar, written by its own AtomicOutput beside the sidecar of the
  // temporary (the names CsvWriter makes, as a pair of `also`), names the target's sidecar.
  const std::pair<fs::path, fs::path> sidecar{"d/.log.tmp-1-2.labels.csv", "d/log.labels.csv"};
  EXPECT_EQ(rethrown<Error>("'d/..log.tmp-1-2.labels.tmp-3-4.csv' and 'd/.log.tmp-1-2.labels.csv'",
                            "d/.log.tmp-1-2.csv", "d/log.csv", std::span(&sidecar, 1)),
            "'d/log.labels.csv' and 'd/log.labels.csv'");
  // What only looks like one stays: another stem, another extension, no digits after "tmp-"
  // (the run's own ".x.tmp-..." naming, which a user's own file would need to copy exactly).
  const std::string other = "'out/.runs.tmp-1-2.h5', 'out/.run.tmp-1-2.csv', 'out/.run.tmp-x.h5'";
  EXPECT_EQ(rethrown<IoError>(other, temp, target), other);
}

}  // namespace
}  // namespace dteach
