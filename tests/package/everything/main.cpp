// Installed dteach end to end: a synthetic labelled log (sim) written to HDF5 and read back (log),
// the recognizer run over it (scoring), the embedded Panda model, and the options of tuning and
// identification validated (so their libraries link). Exit 0 only if every check holds.
#include <dteach/identification/identify.hpp>
#include <dteach/log/io.hpp>
#include <dteach/model/model.hpp>
#include <dteach/model/recursive.hpp>
#include <dteach/recognizer/recognizer.hpp>
#include <dteach/scoring/recognize.hpp>
#include <dteach/sim/signals.hpp>
#include <dteach/tuning/tune.hpp>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <span>
#include <string>

#include <unistd.h>

int run() {
  dteach::sim::SignalOptions o;  // defaults: one 120 s log at 100 Hz
  const dteach::sim::SignalSummary s = dteach::sim::GenerateSignals(o);
  if (!s.ok() || s.logs.size() != 1) return 1;

  const auto file = std::filesystem::temp_directory_path() /
                    ("dteach-consumer-" + std::to_string(static_cast<long>(::getpid())) + ".h5");
  dteach::log::write_hdf5(file, s.logs);
  const auto logs = dteach::log::read_logs(std::span(&file, 1));
  std::filesystem::remove(file);
  if (logs.size() != 1 || logs[0].size() != s.logs[0].size()) return 2;
  const auto result = dteach::scoring::recognize(logs[0], dteach::recognizer::Params{});
  int recognized = 0;
  for (const auto& e : result.events) recognized += e.recognized ? 1 : 0;
  if (recognized == 0 || result.samples != static_cast<std::uint64_t>(logs[0].size())) return 3;

  // The embedded Panda model: joint 1's axis is vertical, so its gravity torque is zero.
  const auto panda = dteach::model::RobotModel::panda();
  dteach::model::RecursiveDynamics dynamics(panda);
  dteach::JointVector q = dteach::JointVector::Constant(7, 0.3), g(7);
  dynamics.gravity(q, g);
  if (panda.dof() != 7 || std::abs(g[0]) > 1e-9 || std::abs(g[1]) < 1.0) return 4;

  dteach::tuning::TuneOptions{}.validate();
  dteach::identification::IdentifyOptions{}.validate();
  std::printf("consumer: %d double taps recognized in %zu samples\n", recognized,
              static_cast<std::size_t>(logs[0].size()));
  return 0;
}

int main() {
  try {
    return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 5;
  }
}
