// Robot model on the Panda (RobotModel::panda()): cost per call of the Workspace dynamics.
// Run with --benchmark_repetitions=10 --benchmark_report_aggregates_only=true for medians.
// Reference (../shared/notes/kdl.md): JntToMass ~1.5 us, one RNE pass ~1.24 us on this machine.
// Limit: the KDL solvers (BM_Gravity .. BM_Position, through KDL) against the recursive ones
//   (BM_Recursive*).
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "dteach/model/recursive.hpp"

namespace {

using dteach::JointVector;
using dteach::model::RecursiveDynamics;
using dteach::model::RobotModel;
using dteach::model::Workspace;

// A pool of random states inside the joint limits, cycled through so that KDL's per-joint pose
// cache (which skips the trigonometry when q repeats) never hits: the figures are worst case.
struct States {
  std::vector<JointVector> q, dq;
};

const States& states() {
  static const States s = [] {
    const RobotModel m = RobotModel::panda();
    States x;
    std::mt19937_64 rng(1);
    for (int k = 0; k < 256; ++k) {
      JointVector q(7), dq(7);
      for (int i = 0; i < 7; ++i) {
        const auto& j = m.calibration().joints[static_cast<std::size_t>(i)];
        q(i) = std::uniform_real_distribution<double>(j.q_min, j.q_max)(rng);
        dq(i) = std::uniform_real_distribution<double>(-j.dq_max, j.dq_max)(rng);
      }
      x.q.push_back(q);
      x.dq.push_back(dq);
    }
    return x;
  }();
  return s;
}

const RobotModel& panda() {
  static const RobotModel m = RobotModel::panda();
  return m;
}

void BM_Gravity(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  JointVector g(7);
  std::size_t k = 0;
  for (auto _ : state) {
    w.gravity(s.q[k++ & 255], g);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_Gravity);

void BM_MassMatrix(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  Eigen::MatrixXd m(7, 7);
  std::size_t k = 0;
  for (auto _ : state) {
    w.mass_matrix(s.q[k++ & 255], m);
    benchmark::DoNotOptimize(m.data());
  }
}
BENCHMARK(BM_MassMatrix);

void BM_Bias(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  JointVector h(7);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & 255;
    w.bias(s.q[i], s.dq[i], h);
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_Bias);

// For comparison with bias(): the two separate KDL passes it replaces.
void BM_CoriolisPlusGravity(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  JointVector c(7), g(7);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & 255;
    w.coriolis(s.q[i], s.dq[i], c);
    w.gravity(s.q[i], g);
    benchmark::DoNotOptimize(c.data());
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_CoriolisPlusGravity);

void BM_Jacobian(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  Eigen::MatrixXd j(6, 7);
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);  // panda_link8 as a point of panda_link7
  std::size_t k = 0;
  for (auto _ : state) {
    w.jacobian(s.q[k++ & 255], 6, flange, j);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_Jacobian);

void BM_Position(benchmark::State& state) {
  Workspace w(panda());
  const States& s = states();
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);
  std::size_t k = 0;
  for (auto _ : state) {
    Eigen::Vector3d p = w.position(s.q[k++ & 255], 6, flange);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_Position);

// The simulator's path (RecursiveDynamics): compare with BM_MassMatrix + BM_Bias (what one arm
// step used to cost in KDL) and BM_Gravity.
void BM_RecursiveMassAndBias(benchmark::State& state) {
  RecursiveDynamics r(panda());
  const States& s = states();
  Eigen::MatrixXd m(7, 7);
  JointVector h(7);
  std::size_t k = 0;
  for (auto _ : state) {
    const std::size_t i = k++ & 255;
    r.mass_and_bias(s.q[i], s.dq[i], m, h);
    benchmark::DoNotOptimize(m.data());
    benchmark::DoNotOptimize(h.data());
  }
}
BENCHMARK(BM_RecursiveMassAndBias);

void BM_RecursiveGravity(benchmark::State& state) {
  RecursiveDynamics r(panda());
  const States& s = states();
  JointVector g(7);
  std::size_t k = 0;
  for (auto _ : state) {
    r.gravity(s.q[k++ & 255], g);
    benchmark::DoNotOptimize(g.data());
  }
}
BENCHMARK(BM_RecursiveGravity);

// One contact's worth of point queries on the frames mass_and_bias leaves (no pose pass).
void BM_RecursivePointJacobian(benchmark::State& state) {
  RecursiveDynamics r(panda());
  r.kinematics(states().q[0]);
  Eigen::Matrix<double, 3, Eigen::Dynamic> j(3, 7);
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);
  for (auto _ : state) {
    r.point_jacobian(6, flange, j);
    Eigen::Vector3d p = r.point_position(6, flange);
    benchmark::DoNotOptimize(j.data());
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_RecursivePointJacobian);

// The one-call forms at a new q (a pose pass each), to compare with BM_Jacobian and BM_Position.
void BM_RecursiveJacobian(benchmark::State& state) {
  RecursiveDynamics r(panda());
  const States& s = states();
  Eigen::MatrixXd j(6, 7);
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);
  std::size_t k = 0;
  for (auto _ : state) {
    r.jacobian(s.q[k++ & 255], 6, flange, j);
    benchmark::DoNotOptimize(j.data());
  }
}
BENCHMARK(BM_RecursiveJacobian);

void BM_RecursivePosition(benchmark::State& state) {
  RecursiveDynamics r(panda());
  const States& s = states();
  const Eigen::Vector3d flange(0.0, 0.0, 0.107);
  std::size_t k = 0;
  for (auto _ : state) {
    Eigen::Vector3d p = r.position(s.q[k++ & 255], 6, flange);
    benchmark::DoNotOptimize(p.data());
  }
}
BENCHMARK(BM_RecursivePosition);

}  // namespace
