// The installed recognizer alone, on a synthetic double tap (two 10 Nm samples on joint 4 0.2 s
// apart, quiet before: Table 2 thresholds): exit 0 only if exactly one double tap is recognized.
#include <dteach/recognizer/params_io.hpp>
#include <dteach/recognizer/recognizer.hpp>

#include <array>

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
