#include "dteach/core/atomic_file.hpp"

#include <gtest/gtest.h>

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

TEST_F(AtomicFileTest, RefusesToOverwriteAnInput) {
  write_text_file_atomic(dir_ / "in.csv", "x");
  EXPECT_THROW(ensure_not_an_input(dir_ / "in.csv", {dir_ / "other.csv", dir_ / "in.csv"}),
               IoError);
  // Same file through a different spelling of the path.
  EXPECT_THROW(ensure_not_an_input(dir_ / "." / "in.csv", {dir_ / "in.csv"}), IoError);
  EXPECT_NO_THROW(ensure_not_an_input(dir_ / "out.h5", {dir_ / "in.csv"}));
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

TEST_F(AtomicFileTest, RefuseExistingOutputUnlessForced) {
  const auto target = dir_ / "out.h5";
  EXPECT_NO_THROW(refuse_existing_output(target, false));
  write_text_file_atomic(target, "x");
  try {
    refuse_existing_output(target, false);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("--force"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(refuse_existing_output(target, true));
  EXPECT_THROW(refuse_existing_output(dir_, true), IoError);  // a directory is never a file output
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

}  // namespace
}  // namespace dteach
