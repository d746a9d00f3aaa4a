#pragma once
/// Base parameters of a linear regression tau = A pi (docs/identification.md, "Base
/// parameters"): the combinations of the parameters that the data determine.
///
/// With the columns of A scaled to unit norm (D = diag of the column norms), a QR decomposition
/// with column pivoting A D^-1 P = Q [R11 R12; 0 R22] picks `rank` independent columns (those
/// with |R_kk| > tolerance |R_00|); the other columns are dependent. Then A pi = A_I beta with
/// beta = pi_I + K pi_D, K = D_I^-1 R11^-1 R12 D_D: each base parameter is one independent
/// parameter plus a fixed combination of the dependent ones. A column of zero norm (a parameter no
/// torque depends on) is dependent with coefficient 0 in every base parameter.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace dteach::identification {

/// Singular-value tolerance of the rank decision, relative to the largest scaled column's
/// diagonal of R: 1e-7 (the floating-point null space of a 7-dof regressor sits near 1e-8 of the
/// largest; its weakest identifiable direction of a designed excitation well above 1e-4).
inline constexpr double kBaseRankTolerance = 1e-7;

struct BaseParameters {
  int rank = 0;                  ///< number of base parameters
  std::vector<int> independent;  ///< column of each base parameter's leading parameter (pivot order)
  std::vector<int> dependent;    ///< the other columns, in increasing order
  /// rank x columns: beta = map pi. map(k, independent[k]) = 1, map(k, independent[l]) = 0 for
  /// l != k; the dependent columns carry K.
  Eigen::MatrixXd map;
  Eigen::VectorXd column_norm;  ///< D: the norm of every column of A
};

/// Base parameters of the columns of `a` (any number of rows: the stacked regressor, or a square
/// R with R^T R = A^T A). `tolerance` as kBaseRankTolerance.
[[nodiscard]] BaseParameters base_parameters(const Eigen::MatrixXd& a,
                                             double tolerance = kBaseRankTolerance);

/// "m2 + 0.5 Izz1 - 0.25 mcx1": a base parameter written out from `names` (one per column),
/// coefficients to 6 significant digits, terms below 1e-12 of the leading one left out.
[[nodiscard]] std::string base_parameter_text(const BaseParameters& b, int k,
                                              const std::vector<std::string>& names);

}  // namespace dteach::identification
