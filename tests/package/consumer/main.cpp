// Runs the installed recognizer on a synthetic double tap; exit 0 only if it is recognized.
#include <dteach/model/model.hpp>
#include <dteach/recognizer/recognizer.hpp>

#include <array>
#include <cmath>

int main() {
  dteach::recognizer::Recognizer r(dteach::recognizer::Params{}, 7);
  std::array<double, 7> zero{};
  int recognized = 0;
  for (int i = 0; i < 300; ++i) {
    std::array<double, 7> f{};
    if (i == 100 || i == 120) f[3] = 10.0;
    if (auto e = r.step({0.01 * i, zero, f})) recognized += e->recognized ? 1 : 0;
  }
  // The embedded Panda model: joint 1's axis is vertical, so its gravity torque is zero.
  const auto panda = dteach::model::RobotModel::panda();
  dteach::model::Workspace ws(panda);
  dteach::JointVector q = dteach::JointVector::Constant(7, 0.3), g(7);
  ws.gravity(q, g);
  const bool model_ok = panda.dof() == 7 && std::abs(g[0]) < 1e-9 && std::abs(g[1]) > 1.0;
  return recognized == 1 && model_ok ? 0 : 1;
}
