// Closed-loop simulation throughput: steps/s of the 7-dof Panda with the cascade controller and
// the momentum observer in the loop (target >= 200,000 steps/s on one core), and the parts.
// Run with --benchmark_repetitions=9 --benchmark_report_aggregates_only=true for the median.
// Limit: target >= 200,000 steps/s on one core.
#include <benchmark/benchmark.h>

#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "dteach/sim/closed_loop.hpp"
#include "dteach/sim/interactions.hpp"

namespace {

using dteach::JointVector;
namespace sim = dteach::sim;
namespace model = dteach::model;

const model::RobotModel& panda() {
  static const model::RobotModel m = model::RobotModel::panda();
  return m;
}

JointVector home() {
  JointVector q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

/// One closed-loop control period (1 kHz, one physics step): sense, controller (with g(q)),
/// observer (on the arm's shared model terms), recorder, arm step. `contacts`: 0, or 1 (a hand spring-damper on the flange).
void BM_ClosedLoopStep(benchmark::State& state) {
  sim::ClosedLoop cl(panda(), sim::ClosedLoopOptions{});
  cl.reset(home());
  cl.set_mode(dteach::controller::Mode::force_free);
  sim::HandPlan plan;
  plan.waypoints = {Eigen::Vector3d(0.1, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.0)};
  plan.segment_s = {2.0, 2.0};
  plan.hold_s = 1e9;
  sim::HandLaw hand(plan);
  cl.step();
  hand.begin(cl.arm().point_position(6, Eigen::Vector3d(0, 0, 0.1)));
  const sim::Contact c{6, Eigen::Vector3d(0, 0, 0.1), Eigen::Vector3d::Zero(), &hand};
  if (state.range(0) > 0) cl.set_contacts({&c, 1});
  cl.start_log(3600.0);  // recording at 100 Hz, as a scenario does
  for (auto _ : state) {
    cl.step();
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClosedLoopStep)->Arg(0)->Arg(1)->ArgName("contacts");

/// The arm alone: M(q), one RNE pass, 7x7 LDLT per step.
void BM_ArmStep(benchmark::State& state) {
  sim::FlexibleJointArm arm(panda());
  arm.reset(home());
  for (auto _ : state) {
    arm.step();
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmStep);

/// The controller's share of a period: g(q) (the arm's gravity-only pass) and the control law.
void BM_ControllerStep(benchmark::State& state) {
  sim::FlexibleJointArm arm(panda());
  arm.reset(home());
  dteach::controller::Controller ctrl(sim::panda_sim_controller_params(), 7);
  ctrl.reset(home());
  dteach::controller::Input in;
  in.q = home();
  in.dq = JointVector::Zero(7);
  in.theta = home();
  in.dtheta = JointVector::Zero(7);
  in.tau_J = JointVector::Zero(7);
  in.g = JointVector::Zero(7);
  in.tau_f = JointVector::Zero(7);
  in.q_set = home();
  in.dq_set = JointVector::Zero(7);
  dteach::controller::Output out;
  for (auto _ : state) {
    arm.gravity(in.g);
    ctrl.step(in, out);
    benchmark::DoNotOptimize(out.tau_m.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ControllerStep);

/// The in-loop observer (estimator::MidpointMomentumObserver) on the arm's shared midpoint terms:
/// no dynamics evaluation of its own, only the 7x7 product and the update.
void BM_SharedTermsObserverStep(benchmark::State& state) {
  sim::FlexibleJointArm arm(panda());
  arm.reset(home());
  arm.step();
  dteach::estimator::MidpointMomentumObserver obs(panda(), sim::default_observer_options());
  JointVector dq = JointVector::Constant(7, 0.1), tau = JointVector::Zero(7), g = JointVector::Zero(7);
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-3;
    dq[0] += 1e-6;
    benchmark::DoNotOptimize(obs.step(t, dq, tau, arm.mass_matrix_mid(), arm.bias_mid(), g).data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SharedTermsObserverStep);

/// The standalone momentum observer (libs/estimator, dteach estimate): M(q) and C dq + g in one
/// RecursiveDynamics pass, M(q +- e dq) for C^T dq (docs/controller.md, E5).
void BM_ObserverStep(benchmark::State& state) {
  dteach::estimator::MomentumObserver obs(panda(), sim::default_observer_options());
  dteach::estimator::Input in{
      .q = home(), .dq = JointVector::Constant(7, 0.1), .tau_J = JointVector::Zero(7)};
  for (auto _ : state) {
    in.t += 1e-3;
    benchmark::DoNotOptimize(obs.step(in).data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ObserverStep);

/// The same with inertia_scale != 1, where g(q) is needed apart from C dq: one gravity pass more.
void BM_ObserverStepInertiaScaled(benchmark::State& state) {
  dteach::estimator::Options o = sim::default_observer_options();
  o.inertia_scale = 1.3;
  dteach::estimator::MomentumObserver obs(panda(), o);
  dteach::estimator::Input in{
      .q = home(), .dq = JointVector::Constant(7, 0.1), .tau_J = JointVector::Zero(7)};
  for (auto _ : state) {
    in.t += 1e-3;
    benchmark::DoNotOptimize(obs.step(in).data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ObserverStepInertiaScaled);

/// For comparison, the dynamics the observer evaluated per sample through KDL (model::Workspace)
/// before it moved to RecursiveDynamics: M(q), M(q +- e dq), C dq and g(q) (three JntToMass, two
/// RNE passes); the observer's own arithmetic on top is ~0.1 us.
void BM_ObserverTermsKdl(benchmark::State& state) {
  model::Workspace ws(panda());
  const JointVector q = home(), dq = JointVector::Constant(7, 0.1);
  const double e = 1e-5 / 0.1;
  JointVector qs(7), c(7), g(7);
  Eigen::MatrixXd m(7, 7), mp(7, 7), mm(7, 7);
  for (auto _ : state) {
    ws.mass_matrix(q, m);
    qs = q + e * dq;
    ws.mass_matrix(qs, mp);
    qs = q - e * dq;
    ws.mass_matrix(qs, mm);
    ws.coriolis(q, dq, c);
    ws.gravity(q, g);
    benchmark::DoNotOptimize(m.data());
    benchmark::DoNotOptimize(mp.data());
    benchmark::DoNotOptimize(mm.data());
    benchmark::DoNotOptimize(c.data());
    benchmark::DoNotOptimize(g.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ObserverTermsKdl);

}  // namespace
