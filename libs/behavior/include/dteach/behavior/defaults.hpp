#pragma once
/// The behaviour's default parameters, owned here so that the closed loop (libs/sim session.hpp)
/// and the open-loop audit (audit.hpp) start from the same values without one needing the other:
/// the recognizer of calibration/panda-sim.yaml (the paper's Table 2 with a = 0.8; that file and
/// docs/simulator.md say why a = 0.99 is too strict for human taps) in the teaching and playback
/// machines. tests/behavior/defaults_test.cpp checks that the shipped file still holds them.
#include "dteach/behavior/playback.hpp"
#include "dteach/behavior/teaching.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::behavior {

/// Table 2 with a = 0.8: c1 = [8, 8, 4, 4, 2, 2, 1] Nm, t1 0.1 s, t2 0.3 s, s 0.1 s, e_v 0.5 deg,
/// e_f 0.5 Nm s, dip 1 (calibration/panda-sim.yaml's `recognizer:` section).
[[nodiscard]] const recognizer::Params& default_recognizer_params();
/// TeachingParams{} with default_recognizer_params().
[[nodiscard]] TeachingParams default_teaching_params();
/// PlaybackParams{} with default_recognizer_params() (its estop_speed, 0.01 rad/s, is the
/// simulated controller's).
[[nodiscard]] PlaybackParams default_playback_params();

}  // namespace dteach::behavior
