// A `.labels.csv` sidecar beside an HDF5 file: read for a one-log file without labels of its
// own, refused (never silently ignored) when the log has labels too or the file has several
// logs, and counted among the files a command reads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"

namespace dteach::log {
namespace {

namespace fs = std::filesystem;

JointLog make_log(const std::string& name, bool with_labels) {
  JointLog g;
  g.meta.name = name;
  g.meta.dof = 2;
  g.layout.dof = 2;
  g.layout.set_channel(Channel::tau_ext, true);
  g.samples.resize(g.layout, 11);
  for (Index r = 0; r < 11; ++r) g.samples.t[r] = 0.1 * static_cast<double>(r);
  g.samples[Channel::q].setZero();
  g.samples[Channel::dq].setZero();
  g.samples[Channel::tau_ext].setZero();
  if (with_labels) g.labels.push_back({LabelKind::push, 0.2, 0.4, 1});
  return g;
}

class Sidecar : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dteach_sidecar_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path h5(const std::vector<JointLog>& logs) const {
    const fs::path p = dir_ / "d.h5";
    write_hdf5(p, logs);
    return p;
  }
  void sidecar(const std::string& text) const { std::ofstream(dir_ / "d.labels.csv") << text; }
  static std::string error_of(const fs::path& p, const std::string& log) {
    try {
      (void)read_log({p, log, Format::hdf5});
    } catch (const InputError& e) {
      return e.what();
    }
    return "(no error)";
  }
  fs::path dir_;
};

TEST_F(Sidecar, LabelsAOneLogFileWithoutLabels) {
  const fs::path p = h5({make_log("run", false)});
  EXPECT_EQ(labels_sidecar_path(p), dir_ / "d.labels.csv");
  EXPECT_TRUE(read_log({p, "run", Format::hdf5}).labels.empty());
  sidecar("kind,t_start,t_end,joint\ndouble_tap,0.3,0.6,2\nteaching,0.7,0.9,\n");
  const JointLog g = read_log({p, "run", Format::hdf5});
  ASSERT_EQ(g.labels.size(), 2u);
  EXPECT_EQ(g.labels[0], (Label{LabelKind::double_tap, 0.3, 0.6, 2}));
  EXPECT_EQ(g.labels[1], (Label{LabelKind::teaching, 0.7, 0.9, 0}));
  // Checked against the log like a CSV log's sidecar: past its end (1 s) is refused.
  sidecar("kind,t_start,t_end,joint\ndouble_tap,0.3,1.6,2\n");
  EXPECT_NE(error_of(p, "run").find("d.labels.csv"), std::string::npos) << error_of(p, "run");
}

TEST_F(Sidecar, TwoDifferentSourcesOfLabelsAreRefused) {
  const fs::path p = h5({make_log("run", true)});
  sidecar("kind,t_start,t_end,joint\ndouble_tap,0.3,0.6,2\n");
  EXPECT_NE(error_of(p, "run").find("a labels sidecar '" + (dir_ / "d.labels.csv").string() +
                                    "' lies beside this file with 1 labels that differ from the "
                                    "log's own 1; keep one source"),
            std::string::npos)
      << error_of(p, "run");
  // The same labels (a CSV export of the log beside it) are one source.
  sidecar("kind,t_start,t_end,joint\npush,0.2,0.4,1\n");
  EXPECT_EQ(read_log({p, "run", Format::hdf5}).labels.size(), 1u);
}

TEST_F(Sidecar, ASidecarBesideSeveralUnlabelledLogsIsRefused) {
  const fs::path p = h5({make_log("a", false), make_log("b", true)});
  sidecar("kind,t_start,t_end,joint\ndouble_tap,0.3,0.6,2\n");
  EXPECT_NE(error_of(p, "a").find("but the file has 2 logs and this one has no labels; a "
                                  "sidecar labels a file of one log"),
            std::string::npos)
      << error_of(p, "a");
  // A labelled log of such a file keeps its own labels.
  EXPECT_EQ(read_log({p, "b", Format::hdf5}).labels, (std::vector<Label>{{LabelKind::push, 0.2, 0.4, 1}}));
}

TEST_F(Sidecar, IsAmongTheFilesACommandReads) {
  const fs::path p = h5({make_log("run", false)});
  const std::vector<fs::path> in = input_files(std::vector<fs::path>{p});
  EXPECT_NE(std::find(in.begin(), in.end(), dir_ / "d.labels.csv"), in.end());
  const std::vector<LogRef> refs = list_logs(std::vector<fs::path>{p});
  const std::vector<fs::path> read = files_read(refs);
  EXPECT_NE(std::find(read.begin(), read.end(), dir_ / "d.labels.csv"), read.end());
}

}  // namespace
}  // namespace dteach::log
