// Cleanup on SIGINT / SIGTERM (interrupt.hpp), deterministically: a child process registers
// temporaries the way the writers do, then signals itself; the parent checks that it ended by
// that signal and that nothing it registered is left.
#include "dteach/core/interrupt.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>

#include "dteach/core/atomic_file.hpp"

namespace dteach {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("dteach-interrupt-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Runs `body` in a child that installs the handlers and then raises `sig`; returns its status.
template <class F>
int run_child(int sig, F body) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    remove_temporaries_on_signal();
    body();
    std::raise(sig);
    ::_exit(0);  // not reached when the signal ends the process
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST(Interrupt, SignalRemovesTemporariesAndTheNewDirectoryOfAnOutputSet) {
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    const fs::path root = scratch("set" + std::to_string(sig));
    const fs::path dir = root / "new-dir";
    const int status = run_child(sig, [&] {
      // Leaked on purpose: the signal ends the process before any destructor could clean up.
      auto* outs = new OutputSet(dir);
      std::ofstream(outs->add(dir / "log.h5")) << "partial";
      std::ofstream(outs->add(dir / "timeline.csv")) << "partial";
      // A labels sidecar its writer made beside the log's temporary.
      outs->adopt_if_written(dir / ".side.tmp.csv", dir / "side.csv");
      std::ofstream(dir / ".side.tmp.csv") << "partial";
      auto* single = new AtomicOutput(root / "single.csv");
      std::ofstream(single->temp_path()) << "partial";
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << "signal " << sig << ": status " << status;
    EXPECT_EQ(WTERMSIG(status), sig);
    EXPECT_FALSE(fs::exists(dir)) << "the set's new directory is left";
    EXPECT_TRUE(fs::is_empty(root)) << "a temporary is left in " << root;
    fs::remove_all(root);
  }
}

TEST(Interrupt, CommittedOutputsAndExistingDirectoriesStay) {
  const fs::path root = scratch("keep");
  const int status = run_child(SIGTERM, [&] {
    auto* outs = new OutputSet(root);  // exists already: not the run's to remove
    std::ofstream(outs->add(root / "done.csv")) << "whole";
    outs->commit();
    auto* open = new AtomicOutput(root / "open.csv");
    std::ofstream(open->temp_path()) << "partial";
  });
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_TRUE(fs::exists(root / "done.csv"));
  EXPECT_EQ(std::distance(fs::directory_iterator(root), fs::directory_iterator{}), 1);
  fs::remove_all(root);
}

TEST(Interrupt, AnIgnoredSignalStaysIgnored) {
  const int status = run_child(SIGTERM, [] {});  // handler installed, SIGTERM ends it
  EXPECT_TRUE(WIFSIGNALED(status));
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::signal(SIGHUP, SIG_IGN);  // as under nohup
    remove_temporaries_on_signal();
    std::raise(SIGHUP);
    ::_exit(7);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st)) << "SIGHUP was not left ignored";
  EXPECT_EQ(WEXITSTATUS(st), 7);
}

}  // namespace
}  // namespace dteach
