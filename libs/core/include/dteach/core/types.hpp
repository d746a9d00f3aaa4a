#pragma once
/// Joint-space vector and matrix types shared by every component.
#include <Eigen/Core>

namespace dteach {

/// One value per joint (any dof).
using JointVector = Eigen::VectorXd;

/// Samples x joints, row-major so one sample's joint values are contiguous (HDF5 and CSV
/// store rows the same way, and step() functions take one row).
using SampleMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Upper bound on joints handled by fixed-capacity per-sample state (no allocation in step()).
inline constexpr int kMaxJoints = 16;

}  // namespace dteach
