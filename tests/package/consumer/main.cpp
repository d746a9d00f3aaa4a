// Runs the installed recognizer on a synthetic double tap; exit 0 only if it is recognized.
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
  return recognized == 1 ? 0 : 1;
}
