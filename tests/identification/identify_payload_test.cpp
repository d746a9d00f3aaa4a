// Payload identification with the arm held (identify_payload.hpp): the flange-to-link map against
// the model's own payload merge, and the load identified from short simulated excitations.
#include "dteach/identification/identify_payload.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/identification/excitation.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {
namespace {

model::RobotModel with_load(const model::Payload& p) {
  const model::RobotModel panda = model::RobotModel::panda();
  model::Calibration c = panda.calibration();
  c.payload = p;
  return panda.with_calibration(c);
}

// A 10 s excitation (seed 5, no taps) simulated with `load` on the flange, with the calibration's
// torque-sensor noise (0.03 Nm per joint).
std::vector<log::JointLog> excitation_with(const model::Payload& load) {
  ExcitationOptions o;
  o.seed = 5;
  o.duration_s = 10.0;
  o.taps = 0;
  return DesignExcitation(o, with_load(load)).logs;
}

model::Payload off_centre() {
  model::Payload p;
  p.name = "off-centre";
  p.mass = 1.5;
  p.com = Eigen::Vector3d(0.04, -0.03, 0.1);
  p.inertia = Eigen::Vector3d(0.004, 0.006, 0.003).asDiagonal();
  return p;
}

// model::with_payload merges a body given in the flange frame into the last link (mass, CoM and
// inertia about the CoM, by the parallel-axis theorem): on a massless link the merged body's
// parameters must equal the map applied to the body's flange-frame parameters.
TEST(IdentifyPayload, FlangeMapMatchesTheModelsMerge) {
  model::Payload p = off_centre();
  p.inertia(0, 1) = p.inertia(1, 0) = 0.0007;
  Eigen::Isometry3d flange = Eigen::Isometry3d::Identity();
  flange.linear() = Eigen::AngleAxisd(-0.7, Eigen::Vector3d(0.2, 0.3, 1.0).normalized()).matrix();
  flange.translation() = Eigen::Vector3d(0.01, -0.02, 0.107);
  model::LinkInertial body;
  body.mass = p.mass;
  body.com = p.com;
  body.inertia = p.inertia;
  const model::LinkInertial merged = model::with_payload(model::LinkInertial{}, p, flange);
  const LinkParams want = to_params(merged);
  const LinkParams got = flange_to_link_map(flange) * to_params(body);
  for (int k = 0; k < kLinkParams; ++k) EXPECT_NEAR(got(k), want(k), 1e-12) << k;
}

// Tolerances: the 2 % of the mass and 5 mm of the CoM. The simulated tau_J carries the
// calibration's 0.03 Nm white noise (0.007 Nm after the 15 Hz low-pass at 1 kHz), which gives
// standard errors of ~1e-4 kg and ~0.1 mm on 10 000 samples; the larger error of the mass/CoM fit
// is the bias of holding the inertia at zero (the hand's 0.0017 kg m^2 moves the fitted CoM by
// < 1 mm), well inside both tolerances. The reported standard errors must be that small too.
void expect_identified(const model::Payload& truth, const PayloadIdentifySummary& s) {
  EXPECT_NEAR(s.payload.mass, truth.mass, 0.02 * truth.mass);
  EXPECT_LT((s.payload.com - truth.com).norm(), 0.005) << s.brief_report();
  EXPECT_GT(s.mass_sd, 0.0);
  EXPECT_LT(s.mass_sd, 0.002);
  EXPECT_LT(s.com_sd.maxCoeff(), 0.0005);
  // The residual drops from the unmodelled load's Nm to the filtered noise.
  EXPECT_GT(s.tau_rms_without.maxCoeff(), 1.0);
  EXPECT_LT(s.tau_rms_with.maxCoeff(), 0.02);
}

TEST(IdentifyPayload, FrankaHandMassAndCom) {
  const model::Payload hand = *model::payload_preset("franka-hand");
  const std::vector<log::JointLog> logs = excitation_with(hand);
  const PayloadIdentifySummary s =
      IdentifyPayload(PayloadIdentifyOptions{}, model::RobotModel::panda(), logs);
  expect_identified(hand, s);
  EXPECT_FALSE(s.inertia_identified);
  EXPECT_TRUE(s.payload.inertia.isZero(0.0));  // held: the built-in Panda has no payload
  EXPECT_NE(s.brief_report().find("0.7"), std::string::npos) << s.brief_report();
}

TEST(IdentifyPayload, OffCentreLoadWithInertia) {
  const model::Payload truth = off_centre();
  const std::vector<log::JointLog> logs = excitation_with(truth);
  const PayloadIdentifySummary held =
      IdentifyPayload(PayloadIdentifyOptions{}, model::RobotModel::panda(), logs);
  expect_identified(truth, held);
  PayloadIdentifyOptions o;
  o.inertia = true;
  const PayloadIdentifySummary s = IdentifyPayload(o, model::RobotModel::panda(), logs);
  expect_identified(truth, s);
  ASSERT_TRUE(s.inertia_identified) << s.full_report();
  // With the inertia fitted the CoM loses the held-inertia bias: within 1 mm.
  EXPECT_LT((s.payload.com - truth.com).norm(), 0.001);
  // Principal moments of a few 1e-3 kg m^2: within 25 % (the option's own criterion).
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(s.payload.inertia(k, k), truth.inertia(k, k), 0.25 * truth.inertia(k, k)) << k;
  }
  // The written file reads back as the same payload (parse_payload, as `--payload FILE` does).
  const model::Payload back = model::parse_payload(payload_yaml(s, {"x.h5"}, "panda"), "test");
  EXPECT_EQ(back.mass, s.payload.mass);
  EXPECT_EQ(back.com, s.payload.com);
  EXPECT_EQ(back.inertia, s.payload.inertia);
}

// A log without motion determines no load: one-line InputError, no crash.
TEST(IdentifyPayload, StaticLogIsRefused) {
  std::vector<log::JointLog> logs = excitation_with(*model::payload_preset("franka-hand"));
  log::JointLog& l = logs[0];
  SampleMatrix& q = l.samples[log::Channel::q];
  SampleMatrix& dq = l.samples[log::Channel::dq];
  for (Eigen::Index k = 1; k < l.size(); ++k) q.row(k) = q.row(0);
  dq.setZero();
  try {
    (void)IdentifyPayload(PayloadIdentifyOptions{}, model::RobotModel::panda(), logs);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no joint moves"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dteach::identification
