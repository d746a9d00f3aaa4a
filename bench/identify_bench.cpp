// Identification cost: inertial + friction parameters from 60 s of 1 kHz 7-dof data (the issue's
// target: under 30 s on this machine). The logs are simulated once, outside the timing.
// Limit: threads:2 at best half of threads:1's wall time.
#include <benchmark/benchmark.h>

#include "dteach/model/model.hpp"
#include "dteach/identification/excitation.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/regressor.hpp"

namespace {

using namespace dteach;

const std::vector<log::JointLog>& logs60() {
  static const std::vector<log::JointLog> logs = [] {
    identification::ExcitationOptions o;
    o.duration_s = 60.0;
    o.taps = 0;
    return identification::DesignExcitation(o, model::RobotModel::panda()).logs;
  }();
  return logs;
}

model::Calibration perturbed() {
  const model::RobotModel m = model::RobotModel::panda();
  model::Calibration c = m.calibration();
  for (int i = 0; i < m.dof(); ++i) {
    model::LinkInertial l = m.link_inertial(i);
    l.mass *= (i % 2) ? 0.7 : 1.3;
    l.inertia *= (i % 2) ? 1.3 : 0.7;
    c.links.push_back(l);
  }
  for (auto& j : c.joints) {
    j.phi1 *= 2.0;
    j.phi2 *= 2.0;
    j.phi3 *= 2.0;
  }
  return c;
}

void BM_IdentifyInertialFriction60s(benchmark::State& state) {
  const auto& logs = logs60();
  const model::RobotModel panda = model::RobotModel::panda();
  const model::RobotModel init = panda.with_calibration(perturbed());
  identification::IdentifyOptions o;
  o.threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    identification::IdentifySummary s = identification::Identify(o, init, logs);
    benchmark::DoNotOptimize(s.samples);
  }
}
// range(0): IdentifyOptions::threads (the same result bits for either).
BENCHMARK(BM_IdentifyInertialFriction60s)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->Repetitions(3)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_Regressor(benchmark::State& state) {
  const model::RobotModel panda = model::RobotModel::panda();
  identification::Regressor reg(panda);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> y(7, 70);
  const double q[7] = {0.1, -0.7, 0.3, -2.0, 0.4, 1.7, 0.2},
               dq[7] = {0.5, -0.2, 0.3, 0.1, -0.4, 0.6, 0.2}, ddq[7] = {1, 2, -1, 0.5, 3, -2, 1};
  for (auto _ : state) {
    reg.compute(q, dq, ddq, y);
    benchmark::DoNotOptimize(y.data());
  }
}
BENCHMARK(BM_Regressor);

}  // namespace
