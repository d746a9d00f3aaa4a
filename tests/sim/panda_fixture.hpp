#pragma once
// The arm the simulator tests run: the built-in Panda (built once per test binary) and the
// home pose of libfranka's examples [rad].
#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"

namespace dteach::sim::fixture {

inline const model::RobotModel& panda() {
  static const model::RobotModel m = model::RobotModel::panda();
  return m;
}

inline JointVector home() {
  JointVector q(7);
  q << 0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785;
  return q;
}

}  // namespace dteach::sim::fixture
