#pragma once
// Private to the identification sources: what the problems of Identify() share.
#include <ceres/ceres.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "dteach/core/progress.hpp"
#include "dteach/identification/identify.hpp"
#include "identify_data.hpp"

namespace dteach::identification::detail {

// The inputs, the joints that move, the robust loss, the summary the problems fill in, and the
// progress count (one unit per Ceres solve).
struct Stages {
  const IdentifyOptions& o;
  const model::RobotModel& initial;
  const Prepared& p;
  const std::vector<bool>& moves;
  const std::unique_ptr<ceres::LossFunction>& loss;
  int passes;  // IRLS passes for a robust loss
  IdentifySummary& s;
  bool all_converged = true;
  const Progress& progress;
  std::int64_t done = 0, total = 0;
  void solved() { skip(1); }
  void skip(std::int64_t units) {
    done += units;
    if (progress && units > 0) progress(done, total);
  }
};

// Rounds of (linear solve with the link friction's shape held, shape refit) at most, after the
// first linear solve: with a shaped link friction the link side has (1 + this) x passes solves.
inline constexpr int kMaxShapeRounds = 30;

// The link side (identify_inertial.cpp): inertial parameters in base-parameter coordinates, with
// the link friction columns when `link_friction`.
void solve_inertial(Stages& st, bool link_friction);

// tau_J minus the link-side friction of `c` at the prepared link velocities (what the inertial
// regression explains when friction is not fitted).
SampleMatrix without_link_friction(const Prepared& p, const model::Calibration& c);

}  // namespace dteach::identification::detail
