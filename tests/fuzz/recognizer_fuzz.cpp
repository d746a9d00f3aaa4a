// Recognizer::step on arbitrary sample streams (any dof, times that stall, jump or go back,
// huge, tiny and non-finite values), with params drawn from the input when they validate.
// Checks the invariants step() promises: window sums never negative, every event's numbers
// finite and in order, samples + skipped = steps.
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "dteach/recognizer/recognizer.hpp"
#include "fuzz_common.hpp"

namespace {
void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "recognizer invariant violated: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace dteach::recognizer;
  dteach::fuzz::Bytes in(data, size);
  const int dof = 1 + in.byte() % dteach::kMaxJoints;
  Params p;
  p.c1.resize(static_cast<std::size_t>(dof));
  for (int i = 0; i < dof; ++i) p.c1[static_cast<std::size_t>(i)] = 0.5 + in.byte() / 16.0;
  if (in.byte() & 1) {
    p.a = in.byte() / 255.0;
    p.t1 = in.byte() / 512.0;
    p.t2 = p.t1 + in.byte() / 256.0;
    p.s = in.byte() / 512.0;
    p.e_v = in.byte() / 8.0;
    p.e_f = in.byte() / 64.0;
  }
  const double hint = 1e-4 * (1 + in.byte());
  try {
    p.validate(dof);
  } catch (const dteach::Error&) {
    return 0;
  }
  Recognizer r(p, dof, hint);
  std::array<double, dteach::kMaxJoints> dq{};
  std::array<double, dteach::kMaxJoints> f{};
  double t = 0.0;
  std::uint64_t steps = 0;
  while (!in.empty()) {
    const std::uint8_t op = in.byte();
    if (op < 220) {
      t += hint * (op % 23);  // sometimes 0: a repeated timestamp
    } else if (op < 240) {
      t += hint * 1e-3 * (op - 219);  // faster than the hint: window entries merge
    } else {
      t = in.real();  // anything: backwards, huge, NaN
    }
    for (int i = 0; i < dof; ++i) {
      dq[static_cast<std::size_t>(i)] = in.value(0.05);
      f[static_cast<std::size_t>(i)] = in.value(12.0);
    }
    const auto e = r.step({t, std::span<const double>(dq.data(), static_cast<std::size_t>(dof)),
                           std::span<const double>(f.data(), static_cast<std::size_t>(dof))});
    ++steps;
    const State& st = r.state();
    check(st.sum_v >= 0 && st.sum_f >= 0, "window sums must stay >= 0");
    check(st.count <= st.window.size(), "window count within capacity");
    check(st.samples + st.skipped == steps, "every step is a sample or skipped");
    if (e) {
      check(e->joint >= 0 && e->joint < dof, "receptor joint in range");
      check(std::isfinite(e->p1) && e->p1 > 0.0, "p1 finite and positive");
      check(std::isfinite(e->t_decided) && e->t_decided >= e->t_p1, "decided after the first peak");
      check(e->recognized == (e->reason == Reason::none), "recognized iff no reason");
    }
  }
  return 0;
}
