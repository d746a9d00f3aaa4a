#pragma once
// Private to dteach_model: the one rule for a link's rotational inertia, shared by the URDF loader
// (robot_model.cpp) and the calibration's link overrides (calibration.cpp).
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <string>

#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::model::detail {

/// `ic` [kg m^2] about the centre of mass: finite, symmetric and physically consistent
/// (principal moments >= 0 and each <= the sum of the other two), otherwise M(q) can lose
/// positive definiteness. Entries are named `prefix` + ixx, ixy, ...; ConfigError from `v`.
inline void check_inertia(const Validator& v, const Eigen::Matrix3d& ic,
                          const std::string& prefix) {
  static constexpr const char* kNames[3][3] = {
      {"ixx", "ixy", "ixz"}, {"ixy", "iyy", "iyz"}, {"ixz", "iyz", "izz"}};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      if (!Validator::within(ic(r, c), unbounded(), unbounded())) {
        v.fail(prefix + kNames[r][c], ic(r, c),
               Validator::rule(unbounded(), unbounded()) + " [kg m^2]");
      }
    }
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = r + 1; c < 3; ++c) {
      if (ic(r, c) != ic(c, r)) {
        v.fail(prefix + kNames[r][c], ic(r, c), "the inertia must be symmetric");
      }
    }
  }
  // Tolerance relative to the largest moment, for rounding.
  const Eigen::Vector3d p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(ic).eigenvalues();
  const double tol = 1e-9 * std::max(1.0, p.cwiseAbs().maxCoeff());
  if (p.minCoeff() < -tol || p(2) > p(0) + p(1) + tol) {
    v.fail("inertia principal moments",
           "(" + format_shortest(p(0)) + ", " + format_shortest(p(1)) + ", " +
               format_shortest(p(2)) + ") [kg m^2]",
           "must be >= 0 and each <= the sum of the other two (physical consistency)");
  }
}

}  // namespace dteach::model::detail
