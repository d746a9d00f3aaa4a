// Base parameters by QR with column pivoting of the column-scaled regressor.
#include "dteach/identification/base_parameters.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>

namespace dteach::identification {

BaseParameters base_parameters(const Eigen::MatrixXd& a, double tolerance) {
  const Eigen::Index cols = a.cols();
  BaseParameters b;
  b.column_norm = a.colwise().norm().transpose();
  const double dmax = cols > 0 ? b.column_norm.maxCoeff() : 0.0;
  // Zero columns leave the factorization: they are dependent whatever the pivoting would say.
  std::vector<int> seen;
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (b.column_norm(c) > 1e-14 * dmax && dmax > 0.0) seen.push_back(static_cast<int>(c));
  }
  const auto ns = static_cast<Eigen::Index>(seen.size());
  if (ns == 0 || a.rows() == 0) {  // nothing seen: every column dependent, no base parameter
    for (Eigen::Index c = 0; c < cols; ++c) b.dependent.push_back(static_cast<int>(c));
    b.map = Eigen::MatrixXd::Zero(0, cols);
    return b;
  }
  Eigen::MatrixXd s(a.rows(), ns);
  for (Eigen::Index k = 0; k < ns; ++k) s.col(k) = a.col(seen[k]) / b.column_norm(seen[k]);
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(s);
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(std::min(s.rows(), ns), ns)
                                .template triangularView<Eigen::Upper>();
  const double r00 = r.rows() > 0 && ns > 0 ? std::abs(r(0, 0)) : 0.0;
  int rank = 0;
  while (rank < std::min<Eigen::Index>(r.rows(), ns) && std::abs(r(rank, rank)) > tolerance * r00)
    ++rank;
  b.rank = rank;
  const Eigen::VectorXi perm = qr.colsPermutation().indices();
  for (int k = 0; k < rank; ++k) b.independent.push_back(seen[static_cast<std::size_t>(perm(k))]);
  std::vector<bool> is_indep(static_cast<std::size_t>(cols), false);
  for (int c : b.independent) is_indep[static_cast<std::size_t>(c)] = true;
  for (Eigen::Index c = 0; c < cols; ++c) {
    if (!is_indep[static_cast<std::size_t>(c)]) b.dependent.push_back(static_cast<int>(c));
  }
  // K in scaled coordinates: R11^-1 R12 over the seen dependent columns (pivot order).
  const Eigen::Index nd = ns - rank;
  Eigen::MatrixXd k_scaled = Eigen::MatrixXd::Zero(rank, nd);
  if (rank > 0 && nd > 0) {
    k_scaled = r.topLeftCorner(rank, rank).triangularView<Eigen::Upper>().solve(
        r.block(0, rank, rank, nd));
  }
  b.map = Eigen::MatrixXd::Zero(rank, cols);
  for (int k = 0; k < rank; ++k) {
    const int ik = b.independent[static_cast<std::size_t>(k)];
    b.map(k, ik) = 1.0;
    for (Eigen::Index j = 0; j < nd; ++j) {
      const int dj = seen[static_cast<std::size_t>(perm(rank + j))];
      // beta_k (scaled) = x_ik + sum_j K_kj x_dj, x = D pi; divided by D_ik for pi units.
      b.map(k, dj) = k_scaled(k, j) * b.column_norm(dj) / b.column_norm(ik);
    }
  }
  return b;
}

std::string base_parameter_text(const BaseParameters& b, int k,
                                const std::vector<std::string>& names) {
  std::string out = names[static_cast<std::size_t>(b.independent[static_cast<std::size_t>(k)])];
  for (int c : b.dependent) {
    const double v = b.map(k, c);
    if (!(std::abs(v) > 1e-12)) continue;
    char buf[48];
    std::snprintf(buf, sizeof buf, " %c %.6g ", v < 0 ? '-' : '+', std::abs(v));
    out += buf + names[static_cast<std::size_t>(c)];
  }
  return out;
}

}  // namespace dteach::identification
