// IdentifyOptions::threads: the regressor passes (A^T A in blocks, the residuals) run on several
// threads and the identification is the same bits for any thread count.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/identification/excitation.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {
namespace {

/// Same size and bytes: NaN-safe and stricter than ==, which would take -0 for +0.
bool same_bits(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(double)) == 0;
}

void expect_same(const IdentifySummary& a, const IdentifySummary& b, const std::string& what) {
  EXPECT_EQ(model::to_yaml(a.calibration), model::to_yaml(b.calibration)) << what;
  EXPECT_EQ(a.full_report(), b.full_report()) << what;
  EXPECT_TRUE(same_bits(a.tau_rms_final, b.tau_rms_final)) << what;
  EXPECT_TRUE(same_bits(a.tau_rms_initial, b.tau_rms_initial)) << what;
  ASSERT_EQ(a.parameters.size(), b.parameters.size()) << what;
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    EXPECT_EQ(std::memcmp(&a.parameters[i].value, &b.parameters[i].value, sizeof(double)), 0)
        << what << ": " << a.parameters[i].name;
  }
}

TEST(IdentifyThreads, SameBitsForOneTwoAndThreeThreads) {
  // The default Panda (link-side sigmoid friction) on a 12 s excitation of its link log only: the
  // inertial problem with link friction refits, i.e. many A^T A passes over ~190 blocks of 64
  // samples, from a start 20 % off in mass.
  const model::RobotModel truth = model::RobotModel::panda();
  ExcitationOptions eo;
  eo.duration_s = 12.0;
  eo.seed = 5;
  eo.taps = 0;
  std::vector<log::JointLog> logs;
  for (const log::JointLog& l : DesignExcitation(eo, truth).logs)
    if (!log::is_motor_log(l.meta)) logs.push_back(l);
  ASSERT_EQ(logs.size(), 1U);
  model::Calibration cal = truth.calibration();
  for (int i = 0; i < truth.dof(); ++i) {
    model::LinkInertial l = truth.link_inertial(i);
    l.mass *= 1.2;
    cal.links.push_back(l);
  }
  const model::RobotModel init = truth.with_calibration(cal);

  IdentifyOptions o;
  o.threads = 1;
  const IdentifySummary one = Identify(o, init, logs);
  ASSERT_TRUE(one.inertial_done);
  ASSERT_GT(one.samples, 64 * 8);  // enough blocks for every thread to fill some
  // The identification moved the masses: the comparison is of a real solve, not of the start.
  EXPECT_NE(model::to_yaml(one.calibration), model::to_yaml(init.calibration()));
  for (const int t : {2, 3}) {
    o.threads = t;
    expect_same(one, Identify(o, init, logs), std::to_string(t) + " threads");
  }
}

TEST(IdentifyThreads, ZeroThreadsIsRefused) {
  IdentifyOptions o;
  o.threads = 0;
  try {
    o.validate();
    FAIL() << "threads = 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("identify option threads = 0"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace dteach::identification
