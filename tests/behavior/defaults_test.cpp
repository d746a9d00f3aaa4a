// The behaviour's defaults (defaults.hpp): the values the shipped calibration file holds, and
// the machines' own defaults apart from the recognizer.
#include "dteach/behavior/defaults.hpp"

#include <gtest/gtest.h>

#include <filesystem>

#include "dteach/recognizer/params_io.hpp"

namespace dteach::behavior {
namespace {

const std::filesystem::path kRoot = DTEACH_SOURCE_DIR;

TEST(Defaults, RecognizerIsTheShippedSimCalibration) {
  // Independent source: the `recognizer:` section of the file users pass to --params.
  const recognizer::Params shipped = recognizer::load_params(kRoot / "calibration/panda-sim.yaml");
  EXPECT_EQ(default_recognizer_params(), shipped);
  // Table 2 of the paper except a (0.99 there).
  recognizer::Params table2;
  EXPECT_EQ(default_recognizer_params().c1, table2.c1);
  EXPECT_EQ(default_recognizer_params().a, 0.8);
  EXPECT_NE(default_recognizer_params().a, table2.a);
  EXPECT_NO_THROW(default_recognizer_params().validate(7));
}

TEST(Defaults, MachinesDifferFromTheirOwnDefaultsOnlyInTheRecognizer) {
  const TeachingParams teach_base;
  const TeachingParams t = default_teaching_params();
  EXPECT_EQ(t.recognizer, default_recognizer_params());
  EXPECT_NO_THROW(t.validate(7));
  EXPECT_EQ(t.teach_force, teach_base.teach_force);
  EXPECT_EQ(t.idle_timeout_s, teach_base.idle_timeout_s);
  EXPECT_EQ(t.median_window, teach_base.median_window);

  const PlaybackParams play_base;
  const PlaybackParams p = default_playback_params();
  EXPECT_EQ(p.recognizer, default_recognizer_params());
  EXPECT_NO_THROW(p.validate(7));
  EXPECT_EQ(p.estop_speed, 0.01);  // calibration/panda-sim.yaml controller.estop_speed
  EXPECT_EQ(p.collision_threshold, play_base.collision_threshold);
  EXPECT_EQ(p.mode, play_base.mode);
}

}  // namespace
}  // namespace dteach::behavior
