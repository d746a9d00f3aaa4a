// Realistic simulation (libs/sim realism.hpp, docs/simulator.md "Realistic simulation"): the
// profile's YAML and draws, and what it does to tau_ext: model error makes the estimate ring after
// a tap, at the transmission's attenuation per period, and the offsets sit under it at rest.
#include "dteach/sim/realism.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/controller/controller.hpp"
#include "dteach/sim/closed_loop.hpp"
#include "panda_fixture.hpp"

namespace dteach::sim {
namespace {

using fixture::home;
using fixture::panda;

class HalfSine final : public ForceLaw {
 public:
  HalfSine(double t0, double duration, Eigen::Vector3d peak) : t0_(t0), T_(duration), f_(peak) {}
  Eigen::Vector3d force(double t, const Eigen::Vector3d&, const Eigen::Vector3d&) const noexcept override {
    if (t < t0_ || t > t0_ + T_) return Eigen::Vector3d::Zero();
    return f_ * std::sin(std::numbers::pi * (t - t0_) / T_);
  }
  bool state_dependent() const noexcept override { return false; }

 private:
  double t0_, T_;
  Eigen::Vector3d f_;
};

std::string message_of(const std::string& text) {
  try {
    (void)parse_realism(text, "file 'r.yaml'");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Realism, ShippedProfileAndNone) {
  const RealismProfile& p = panda_realism();
  EXPECT_TRUE(p.enabled());
  EXPECT_EQ(p.name, "panda");
  EXPECT_EQ(p.offset.lo, 0.3);  // the measured 0.3-0.9 Nm of a real tau_ext_hat_filtered
  EXPECT_EQ(p.offset.hi, 0.9);
  EXPECT_FALSE(load_realism("none").enabled());
  EXPECT_FALSE(RealismProfile{}.enabled());
  EXPECT_EQ(load_realism("panda").link_inertia, p.link_inertia);
}

TEST(Realism, BadFilesAreOneLineErrors) {
  EXPECT_NE(message_of("realism:\n  sensor: {ofset: 1}\n").find("realism.sensor.ofset: unknown key"),
            std::string::npos);
  EXPECT_NE(message_of("realism:\n  sensor: {offset: [0.9, 0.3]}\n")
                .find("realism.sensor.offset: range [0.9, 0.3]: lo must be <= hi"),
            std::string::npos);
  EXPECT_NE(message_of("realism:\n  model_error: {link_mass: 0.8}\n")
                .find("realism file 'r.yaml' link_mass = 0.8"),
            std::string::npos)
      << message_of("realism:\n  model_error: {link_mass: 0.8}\n");
  EXPECT_NE(message_of("other: 1\n").find("expected a top-level 'realism:' map"), std::string::npos);
  // The name is recorded in every log's one-line metadata: a line break in it is refused at its
  // key, shown escaped.
  const std::string m = message_of("realism:\n  name: \"two\\nlines\"\n");
  EXPECT_NE(m.find("realism.name: 'two\\nlines': expected one line of text"), std::string::npos) << m;
  EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  EXPECT_NE(message_of("realism:\n  name: \" padded\"\n").find("realism.name"), std::string::npos);
  EXPECT_NE(message_of("realism:\n  name: \"padded \"\n").find("realism.name: 'padded ': expected"),
            std::string::npos);
}

TEST(Realism, DrawsAreDeterministicPerSeedAndWithinTheProfile) {
  const RealismProfile& p = panda_realism();
  const auto a = draw_realism(p, panda(), 5), b = draw_realism(p, panda(), 5);
  const auto c = draw_realism(p, panda(), 6);
  EXPECT_EQ(a->offset, b->offset);
  EXPECT_EQ(a->mass_scale, b->mass_scale);
  EXPECT_EQ(a->plant->link_inertial(3).mass, b->plant->link_inertial(3).mass);
  EXPECT_NE(a->offset, c->offset);
  for (int j = 0; j < 7; ++j) {
    EXPECT_GE(std::abs(a->offset[j]), 0.3);
    EXPECT_LE(std::abs(a->offset[j]), 0.9);
    EXPECT_LE(std::abs(a->drift[j]), p.drift);
    EXPECT_NEAR(a->mass_scale[j], 1.0, p.link_mass);
    EXPECT_NEAR(a->friction_scale[j], 1.0, 0.2 + 1e-12);
    // The plant's link 3 (index 2) carries the drawn mass error; the nominal model is untouched.
    EXPECT_DOUBLE_EQ(a->plant->link_inertial(j).mass,
                     j == 6 ? panda().link_inertial(j).mass * a->mass_scale[j] + a->payload.mass
                            : panda().link_inertial(j).mass * a->mass_scale[j]);
    EXPECT_DOUBLE_EQ(a->plant->calibration().joints[static_cast<std::size_t>(j)].phi1,
                     panda().calibration().joints[static_cast<std::size_t>(j)].phi1 *
                         a->friction_scale[j]);
  }
}

/// Successive same-sign peak ratios of the second difference of x (1 kHz samples) from its
/// largest positive peak on, while the peaks stay above `floor`. The second difference removes
/// the observer's slow first-order decay (its second difference is (K h)^2 = 0.25 % of it) and
/// keeps a damped sinusoid's exponential rate.
std::vector<double> ring_ratios(const std::vector<double>& x, double floor, double* period = nullptr) {
  std::vector<double> s;
  for (std::size_t k = 2; k < x.size(); ++k) s.push_back(x[k] - 2.0 * x[k - 1] + x[k - 2]);
  std::vector<double> peaks;
  std::vector<double> at;
  for (std::size_t k = 1; k + 1 < s.size(); ++k)
    if (s[k] > s[k - 1] && s[k] >= s[k + 1] && s[k] > 0.0) peaks.push_back(s[k]), at.push_back(static_cast<double>(k));
  if (period != nullptr && at.size() > 4) *period = (at[4] - at[0]) / 4.0;
  const auto top = std::max_element(peaks.begin(), peaks.end());
  std::vector<double> r;
  for (auto it = top; it != peaks.end() && std::next(it) != peaks.end(); ++it) {
    if (*std::next(it) < floor) break;
    r.push_back(*std::next(it) / *it);
  }
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? std::nan("") : v[v.size() / 2];
}

TEST(Realism, TauExtRingsAfterATapAtTheTransmissionsAttenuation) {
  // A 40 N, 20 ms tap on link 4 of the arm, sensor noise off so the decay can be read. Clean, the
  // exact observer cancels the joints' ringing (docs/simulator.md section 3); with the panda
  // profile's model error the estimate carries (M_nominal - M_plant) ddq and rings. The ring is the
  // transmission's: the controller's loops are opened (force-free with k_torque = k_velocity = 0,
  // no friction: tau_m = g(q)), so the only damping left is D between motor and link, and every
  // mode of joints 1-4 (D / K = 7.7e-4 s on each) is a damped oscillator of the closed form
  //   zeta = D / (2 sqrt(K m)) = (D / K) omega_n / 2,  attenuation per period
  //   exp(-2 pi zeta / sqrt(1 - zeta^2)),
  // m the mode's inertia (from the measured period: omega_d = omega_n sqrt(1 - zeta^2)). The
  // identification measures the attenuation as the successive peak ratios of tau_J's ringing
  // (docs/identification.md): here on tau_J and on tau_ext, after a second difference that removes
  // the observer's slow first-order decay and keeps a damped sinusoid's rate.
  //
  // Two runs: (1) the panda profile as shipped, on the locked arm (the controller in the loop):
  // tau_ext's ring has tau_J's attenuation; (2) the loops opened, where the closed form holds,
  // with the model error and the observer gain magnified (inertia x 1 +- 0.5, K = 500 1/s) so
  // that the ring stands far above the observer's own decay for many periods: its amplitude is
  // the error's, its decay is the transmission's.
  RealismProfile p = panda_realism();
  p.encoder_resolution = 0.0;
  p.velocity_noise = 0.0;
  RealismProfile big = p;
  big.link_inertia = 0.5;
  big.link_mass = 0.2;
  big.gain = 500.0;
  const int joint = 0;  // the tap's receptor (the force along y at link 4 turns joint 1)
  bool open = true;
  auto run = [&](bool real, std::vector<double>& ext, std::vector<double>& tj) {
    ClosedLoopOptions o;
    o.arm.noise_scale = 0.0;
    if (open) {
      o.arm.friction = false;
      o.friction_compensation = false;
      // The observer's link-side friction term must go with the arm's friction: left in, it
      // would subtract a friction tau_J does not carry and make the clean estimate ring too.
      o.observer.friction = false;
      o.controller.k_torque.setZero();
      o.controller.k_velocity.setZero();
    }
    const RealismProfile& rp = open ? big : p;
    if (real) o.realism = draw_realism(rp, panda(), 3);
    if (rp.gain > 0.0) o.observer.gain = JointVector::Constant(7, rp.gain);
    ClosedLoop cl(panda(), o);
    cl.reset(home());
    if (open) cl.set_mode(controller::Mode::force_free);
    HalfSine tap(0.2, 0.02, Eigen::Vector3d(0.0, 40.0, 0.0));
    const Contact c{3, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), &tap};
    cl.set_contacts({&c, 1});
    while (cl.time() < 0.8) {
      cl.step();
      if (cl.time() > 0.225) {
        ext.push_back(cl.tau_ext()[joint]);
        tj.push_back(cl.arm().tau_J()[joint]);
      }
    }
  };
  std::vector<double> ext, tj, ext0, tj0;
  run(true, ext, tj);
  run(false, ext0, tj0);
  double period_ms = 0.0, period_j = 0.0;
  const std::vector<double> re = ring_ratios(ext, 1e-5, &period_ms), rj = ring_ratios(tj, 1e-4, &period_j);
  const double a_ext = median(re), a_j = median(rj);
  // Closed form at the measured period (fixed point in zeta; two iterations converge to 1e-6).
  const auto& jc = panda().calibration().joints[0];
  const double wd = 2.0 * std::numbers::pi / (1e-3 * period_j);
  double zeta = 0.0;
  for (int it = 0; it < 5; ++it) zeta = jc.damping / jc.stiffness * (wd / std::sqrt(1.0 - zeta * zeta)) / 2.0;
  const double a_model = std::exp(-2.0 * std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta));
  double ring = 0.0, ring0 = 0.0;
  for (std::size_t k = 20; k < 120; ++k) {
    ring = std::max(ring, std::abs(ext[k] - 2.0 * ext[k - 1] + ext[k - 2]));
    ring0 = std::max(ring0, std::abs(ext0[k] - 2.0 * ext0[k - 1] + ext0[k - 2]));
  }
  std::printf("joint 1 ring: period %.1f ms (tau_J %.1f ms), attenuation per period tau_ext %.3f "
              "(%zu periods), tau_J %.3f (%zu), closed form %.3f (zeta %.4f); second difference "
              "realistic %.2e, clean %.2e Nm\n",
              period_ms, period_j, a_ext, re.size(), a_j, rj.size(), a_model, zeta, ring, ring0);
  EXPECT_GT(ring, 10.0 * ring0);  // clean, tau_ext does not ring
  ASSERT_GE(re.size(), 4U);
  ASSERT_GE(rj.size(), 4U);
  EXPECT_NEAR(period_ms, period_j, 1.0);
  EXPECT_NEAR(a_ext, a_j, 0.02);
  EXPECT_NEAR(a_ext, a_model, 0.03);
  EXPECT_NEAR(a_j, a_model, 0.03);

  // (1) As shipped, locked: the controller changes the mode (less damped than the transmission
  // alone) but tau_ext still rings at tau_J's attenuation.
  open = false;
  std::vector<double> lext, ltj;
  run(true, lext, ltj);
  const std::vector<double> le = ring_ratios(lext, 1e-5), lj = ring_ratios(ltj, 1e-4);
  std::printf("locked, panda profile: attenuation per period tau_ext %.3f (%zu periods), tau_J "
              "%.3f (%zu)\n", median(le), le.size(), median(lj), lj.size());
  ASSERT_GE(le.size(), 4U);
  // 0.03, as for the closed form: since friction acts on the link side (docs/model.md), tau_J
  // carries the plant's friction at dq and the observer subtracts its own (the profile's friction
  // error, x 0.8-1.2), a term in phase with dq rather than ddq (measured: 0.746 vs 0.718).
  EXPECT_NEAR(median(le), median(lj), 0.03);
}

}  // namespace
}  // namespace dteach::sim
