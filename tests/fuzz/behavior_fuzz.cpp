// The teaching and playback machines' step() on arbitrary input streams: no crash, no UB, and
// outputs that stay finite whenever the inputs are.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "dteach/behavior/playback.hpp"
#include "dteach/behavior/teaching.hpp"
#include "dteach/behavior/trajectory.hpp"
#include "fuzz_common.hpp"

namespace {
constexpr int kDof = 7;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "behaviour invariant violated: %s\n", what);
    std::abort();
  }
}

dteach::behavior::Trajectory line(int points) {
  dteach::behavior::Trajectory tr;
  tr.t.resize(points);
  tr.q.setZero(points, kDof);
  tr.dq.setZero(points, kDof);
  tr.tau_ext.setZero(points, kDof);
  for (int i = 0; i < points; ++i) {
    tr.t[i] = 0.01 * i;
    tr.q(i, 0) = 0.001 * i;
    tr.dq(i, 0) = 0.1;
  }
  return tr;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dteach::behavior;
  dteach::fuzz::Bytes in(data, size);
  const bool teaching = (in.byte() & 1) != 0;
  static const Trajectory traj = line(50);
  TeachingMachine teach(TeachingParams{}, kDof);
  PlaybackParams pp;
  if (in.byte() & 1) pp.mode = PlaybackMode::via_point;
  PlaybackMachine play(pp, traj);
  std::array<double, kDof> q{};
  std::array<double, kDof> dq{};
  std::array<double, kDof> f{};
  double t = 0.0;
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    t = op < 240 ? t + 1e-3 * (op % 7) : in.real();
    bool finite = std::isfinite(t);
    for (int i = 0; i < kDof; ++i) {
      q[i] = in.value(1.0);
      dq[i] = in.value(0.1);
      f[i] = in.value(12.0);
      finite = finite && std::isfinite(q[i]) && std::isfinite(dq[i]) && std::isfinite(f[i]);
    }
    if (teaching) {
      const TeachingOutput& o = teach.step({t, q, dq, f});
      if (finite) check(o.q_set.allFinite(), "teaching set point finite");
    } else {
      const PlaybackOutput& o = play.step({t, q, dq, f, (op & 0x80) != 0});
      if (finite) check(o.q_set.allFinite() && o.dq_set.allFinite(), "playback set point finite");
    }
  }
  if (teaching) static_cast<void>(teach.finish(t));
  return 0;
}
