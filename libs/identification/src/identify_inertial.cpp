// The link-side problem of Identify(): inertial parameters (and link friction) in base-parameter
// coordinates (docs/identification.md, "Base parameters" and "Inertial parameters").
//
// The data term is linear, |A theta - tau|^2. Its base parameters (QR with column pivoting of the
// column-scaled regressor) split theta into independent parameters, which Ceres moves, and
// dependent ones, which keep their initial values exactly: the directions the logs cannot see
// stay where the start put them, and the problem Ceres solves is full rank and scaled to unit
// columns, so it converges in a few iterations whatever the log length.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <string>
#include <vector>

#include "dteach/identification/base_parameters.hpp"
#include "dteach/identification/regressor.hpp"
#include "identify_problem.hpp"
#include "identify_stages.hpp"

namespace dteach::identification::detail {

namespace {

// The change of the link-side friction's shape (in units of the curve's own scale, refit_shape)
// below which it has settled: 1e-4 of the scale moves the friction torque by ~phi1 1e-4 / 4 (3e-5
// Nm on the Panda), far below the filtered sensor noise (0.005 Nm).
constexpr double kShapeTolerance = 1e-4;

bool consistent(const LinkParams& pi) {
  Eigen::LLT<Eigen::Matrix4d> llt(pseudo_inertia(pi));
  return llt.info() == Eigen::Success;
}

// r_F x + r_H theta_H - z over the free (scaled) parameters x; the Jacobian is constant. With
// `physical`, a step to a link that is not physically consistent is refused (Evaluate fails, so
// Ceres shrinks its trust region): every value accepted is a physical link.
class BaseCost : public ceres::CostFunction {
 public:
  BaseCost(Eigen::MatrixXd jac, Eigen::VectorXd offset, const std::vector<int>* free,
           const Eigen::VectorXd* dinv, Eigen::VectorXd theta0, int links, bool physical)
      : jac_(std::move(jac)),
        offset_(std::move(offset)),
        free_(free),
        dinv_(dinv),
        theta0_(std::move(theta0)),
        links_(links),
        physical_(physical) {
    set_num_residuals(static_cast<int>(offset_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(free_->size()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    const auto nf = static_cast<Eigen::Index>(free_->size());
    const Eigen::Map<const Eigen::VectorXd> xv(x[0], nf);
    if (physical_) {
      Eigen::VectorXd theta = theta0_;
      for (Eigen::Index k = 0; k < nf; ++k) {
        const int c = (*free_)[static_cast<std::size_t>(k)];
        theta(c) = xv(k) * (*dinv_)(c);
      }
      for (int i = 0; i < links_; ++i) {
        if (!consistent(theta.segment<10>(10 * i))) return false;
      }
    }
    Eigen::Map<Eigen::VectorXd>(residuals, offset_.size()) = jac_ * xv + offset_;
    if (jacobians && jacobians[0]) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], jac_.rows(), jac_.cols()) = jac_;
    }
    return true;
  }

 private:
  Eigen::MatrixXd jac_;
  Eigen::VectorXd offset_;
  const std::vector<int>* free_;
  const Eigen::VectorXd* dinv_;
  Eigen::VectorXd theta0_;
  int links_;
  bool physical_;
};

// Makes every link of `theta` physically consistent without changing any predicted torque:
// alternating projections between the torque-equivalent set (theta + the null space of the
// scaled A^T A over the parameters some torque depends on; the others stay at theta0) and the
// consistent set (each link's pseudo-inertia with its eigenvalues lifted to 1e-4 of its largest).
// Both sets are convex, so the iteration converges to a point of their intersection when there
// is one (the true robot is one); it starts at the held point, so it moves no further than needed
// in the sense of the projections.
template <class Wanted>
void restore_consistency(Eigen::VectorXd& theta, const Eigen::VectorXd& theta0,
                         const Eigen::MatrixXd& ata, const Eigen::VectorXd& d,
                         const Eigen::VectorXd& dinv, int n, const Wanted& wanted, double lmax,
                         IdentifySummary& s) {
  std::vector<int> mov;
  for (Eigen::Index c = 0; c < 10 * n; ++c) {
    if (dinv(c) > 0.0 && wanted(static_cast<int>(c))) mov.push_back(static_cast<int>(c));
  }
  const auto nm = static_cast<Eigen::Index>(mov.size());
  Eigen::MatrixXd sm(nm, nm);
  for (Eigen::Index a = 0; a < nm; ++a) {
    for (Eigen::Index b = 0; b < nm; ++b)
      sm(a, b) = ata(mov[static_cast<std::size_t>(a)], mov[static_cast<std::size_t>(b)]) *
                 dinv(mov[static_cast<std::size_t>(a)]) * dinv(mov[static_cast<std::size_t>(b)]);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(sm);
  std::vector<Eigen::Index> null;
  for (Eigen::Index k = 0; k < nm; ++k) {
    if (es.eigenvalues()(k) <= kBaseRankTolerance * kBaseRankTolerance * lmax) null.push_back(k);
  }
  Eigen::MatrixXd nb(nm, static_cast<Eigen::Index>(null.size()));
  for (std::size_t k = 0; k < null.size(); ++k) nb.col(static_cast<Eigen::Index>(k)) = es.eigenvectors().col(null[k]);
  Eigen::VectorXd y0(nm);
  for (Eigen::Index k = 0; k < nm; ++k) y0(k) = theta(mov[static_cast<std::size_t>(k)]) * d(mov[static_cast<std::size_t>(k)]);
  Eigen::VectorXd t = theta;
  auto all_consistent = [&](const Eigen::VectorXd& v) {
    for (int i = 0; i < n; ++i) {
      if (!consistent(v.segment<10>(10 * i))) return false;
    }
    return true;
  };
  for (int it = 0; it < 20000 && !all_consistent(t); ++it) {
    for (int i = 0; i < n; ++i) {
      LinkParams pi = t.segment<10>(10 * i);
      if (consistent(pi)) continue;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> ej(pseudo_inertia(pi));
      Eigen::Vector4d ev = ej.eigenvalues();
      const double floor = 1e-3 * std::max(ev.maxCoeff(), 1e-12);
      ev = ev.cwiseMax(floor);
      const Eigen::Matrix4d j = ej.eigenvectors() * ev.asDiagonal() * ej.eigenvectors().transpose();
      // J = [[Sigma, h], [h^T, m]], I = tr(Sigma) 1 - Sigma.
      const double tr = j(0, 0) + j(1, 1) + j(2, 2);
      pi << j(3, 3), j(0, 3), j(1, 3), j(2, 3), tr - j(0, 0), -j(0, 1), -j(0, 2), tr - j(1, 1),
          -j(1, 2), tr - j(2, 2);
      t.segment<10>(10 * i) = pi;
    }
    // Back onto the torque-equivalent set: y0 + N N^T (y - y0), the rest at theta0.
    Eigen::VectorXd y(nm);
    for (Eigen::Index k = 0; k < nm; ++k) y(k) = t(mov[static_cast<std::size_t>(k)]) * d(mov[static_cast<std::size_t>(k)]);
    y = y0 + nb * (nb.transpose() * (y - y0));
    t.head(10 * n) = theta0.head(10 * n);
    for (Eigen::Index k = 0; k < nm; ++k) t(mov[static_cast<std::size_t>(k)]) = y(k) * dinv(mov[static_cast<std::size_t>(k)]);
  }
  if (all_consistent(t)) {
    theta = t;
  } else {
    s.warnings.push_back("no physically consistent parameters predict the identified torques "
                         "(alternating projections did not meet): the links stay as identified");
  }
}

std::vector<std::string> column_names(const model::RobotModel& m, const LinkFriction* lf) {
  std::vector<std::string> names;
  for (const std::string& l : m.link_names()) {
    for (const char* k : link_param_names()) names.push_back(l + "." + k);
  }
  if (lf) {
    for (int j = 0; j < m.dof(); ++j) {
      for (const std::string& k : lf->names()) names.push_back(joint_name(m, j) + ".link_" + k);
    }
  }
  return names;
}

// The shape parameters' names and values of joint j (sigmoid: phi2, phi3; stribeck: velocity).
std::vector<std::pair<std::string, double>> shape_of(const LinkFriction& lf, int j) {
  const std::array<double, 2>& sh = lf.shape[static_cast<std::size_t>(j)];
  if (lf.model == FrictionModel::sigmoid) return {{"phi2", sh[0]}, {"phi3", sh[1]}};
  if (lf.model == FrictionModel::stribeck) return {{"stribeck_velocity", sh[0]}};
  return {};
}

// The link-side friction's shape refitted with the inertial parameters held (docs/
// identification.md, "Friction on the link side"): per moving joint, the whole friction model
// (MotorCost without its B term) fitted to tau_J minus the inertial part of the prediction `theta`, with
// the loss weights of `weights` (null: none). Returns the largest change of a shape parameter in
// units of the curve's own scale (|d phi2| / phi2, |d phi3| phi2, |d v_s| / v_s); `sd` gets the
// shape's standard deviations.
double refit_shape(const Stages& st, const Prepared& p, LinkFriction& lf,
                   const Eigen::VectorXd& theta, const RowMatrix* weights,
                   std::vector<std::array<double, 2>>& sd) {
  const int n = p.dof;
  const int w = lf.per_joint();
  const RowMatrix res = link_residuals(st.initial, p, &lf, theta);
  const Eigen::Index rows = res.rows();
  const Eigen::VectorXd zeros = Eigen::VectorXd::Zero(rows);  // MotorCost's ddtheta: no B term
  double change = 0.0;
  for (int j = 0; j < n; ++j) {
    if (!st.moves[static_cast<std::size_t>(j)]) continue;
    const Eigen::VectorXd c = theta.segment(10 * n + w * j, w);
    Eigen::VectorXd vel = p.dq.col(j), rhs(rows), sw(rows);
    double b[4];
    for (Eigen::Index k = 0; k < rows; ++k) {
      lf.basis(j, vel(k), b);
      double f = 0.0;
      for (int i = 0; i < w; ++i) f += c(i) * b[i];
      rhs(k) = res(k, j) + f;  // tau_J minus the inertial part
      sw(k) = weights ? std::sqrt((*weights)(k, j)) : 1.0;
    }
    std::array<double, 2>& sh = lf.shape[static_cast<std::size_t>(j)];
    std::vector<double> fv;
    if (lf.model == FrictionModel::sigmoid) {
      fv = {std::max(c(0), 0.0), sh[0], sh[1]};
    } else {
      fv = {std::max(c(0), 0.0), std::max(c(1), 0.0), c(2), std::max(c(3), 0.0), sh[0]};
    }
    double b_none = 0.0;
    ceres::Problem problem;
    problem.AddResidualBlock(new MotorCost(&zeros, &vel, &rhs, &sw, lf.model), nullptr, &b_none,
                             fv.data());
    problem.SetParameterBlockConstant(&b_none);
    problem.SetParameterLowerBound(fv.data(), 0, 0.0);
    if (lf.model == FrictionModel::sigmoid) {
      problem.SetParameterLowerBound(fv.data(), 1, 1e-3);
      problem.SetParameterUpperBound(fv.data(), 1, 1e3);
      problem.SetParameterLowerBound(fv.data(), 2, -1.0);
      problem.SetParameterUpperBound(fv.data(), 2, 1.0);
    } else {
      problem.SetParameterLowerBound(fv.data(), 1, 0.0);
      problem.SetParameterLowerBound(fv.data(), 3, 0.0);
      problem.SetParameterLowerBound(fv.data(), 4, 1e-3);
    }
    ceres::Solver::Summary cs;
    ceres::Solve(solver_options(st.o), &problem, &cs);
    const std::array<double, 2> old = sh;
    if (lf.model == FrictionModel::sigmoid) {
      sh = {fv[1], fv[2]};
      change =
          std::max({change, std::abs(sh[0] - old[0]) / old[0], std::abs(sh[1] - old[1]) * old[0]});
    } else {
      sh = {fv[4], 0.0};
      change = std::max(change, std::abs(sh[0] - old[0]) / old[0]);
    }
    // Standard deviations as on the motor side: the residual variance with the filter's
    // effective sample count.
    const double n_eff =
        std::max(1.0, static_cast<double>(rows) * std::min(1.0, 2.0 * st.o.filter.cutoff_hz * p.h));
    const int nf = static_cast<int>(fv.size());
    const double sigma2 = 2.0 * cs.final_cost / std::max(1.0, n_eff - nf);
    const double scale = sigma2 * n_eff / static_cast<double>(rows);
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> pairs = {{fv.data(), fv.data()}};
    std::vector<double> cff(static_cast<std::size_t>(nf * nf), kNaN);
    if (cov.Compute(pairs, &problem)) cov.GetCovarianceBlock(fv.data(), fv.data(), cff.data());
    auto sd_of = [&](int k) {
      return std::sqrt(std::max(0.0, scale * cff[static_cast<std::size_t>(k * nf + k)]));
    };
    sd[static_cast<std::size_t>(j)] = lf.model == FrictionModel::sigmoid
                                          ? std::array<double, 2>{sd_of(1), sd_of(2)}
                                          : std::array<double, 2>{sd_of(4), kNaN};
  }
  return change;
}

// The rounds converge linearly (the shape and the inertial parameters are coupled: a ratio of
// ~0.9 per round from the perturbed start). Aitken's extrapolation of three successive shapes,
// per parameter, jumps to the limit of such a geometric sequence: s2 + d2 r / (1 - r) with
// d = successive changes and r = d2 / d1, when 0 < r < 0.95 (a contraction); then the rounds go on
// from there, so a wrong jump is corrected like any start.
void extrapolate(const std::vector<std::vector<std::array<double, 2>>>& h, LinkFriction& lf) {
  const int k_max = lf.model == FrictionModel::sigmoid ? 2 : 1;
  for (std::size_t j = 0; j < lf.shape.size(); ++j) {
    for (int k = 0; k < k_max; ++k) {
      const auto kk = static_cast<std::size_t>(k);
      const double d1 = h[1][j][kk] - h[0][j][kk], d2 = h[2][j][kk] - h[1][j][kk];
      if (d1 == 0.0) continue;
      const double r = d2 / d1;
      if (!(r > 0.0 && r < 0.95)) continue;
      double v = h[2][j][kk] + d2 * r / (1.0 - r);
      // The refit's bounds (sigmoid phi2 in [1e-3, 1e3], phi3 in [-1, 1]; Stribeck v_s >= 1e-3).
      v = k == 0 ? std::clamp(v, 1e-3, 1e3) : std::clamp(v, -1.0, 1.0);
      lf.shape[j][kk] = v;
    }
  }
}

}  // namespace

SampleMatrix without_link_friction(const Prepared& p, const model::Calibration& c) {
  SampleMatrix tau = p.tau;
  for (int j = 0; j < p.dof; ++j) {
    const model::JointCalibration& jc = c.joints[static_cast<std::size_t>(j)];
    for (Eigen::Index k = 0; k < tau.rows(); ++k) tau(k, j) -= model::link_friction(jc, p.dq(k, j));
  }
  return tau;
}

void solve_inertial(Stages& st, bool link_friction) {
  const IdentifyOptions& o = st.o;
  const model::RobotModel& initial = st.initial;
  const std::vector<bool>& moves = st.moves;
  const int n = initial.dof();
  IdentifySummary& s = st.s;
  // Without link friction columns, tau_J minus the calibration's (known) link-side friction is
  // what the link dynamics explain; with them, the columns stand for the whole link-side friction.
  Prepared p = st.p;
  if (!link_friction) p.tau = without_link_friction(st.p, s.calibration);
  // The sigmoid's offset is held (not a column): its link share is known friction.
  if (link_friction && o.friction_model == FrictionModel::sigmoid) {
    for (int j = 0; j < n; ++j) {
      const model::JointCalibration& jc = s.calibration.joints[static_cast<std::size_t>(j)];
      p.tau.col(j).array() -= jc.friction_link_share * jc.offset;
    }
  }

  // The link-side friction in the --friction-model's form: its linear coefficients are columns,
  // its shape (the sigmoid's phi2, phi3) is held per linear solve and refitted between them.
  LinkFriction lf_store{o.friction_model,
                        std::vector<std::array<double, 2>>(static_cast<std::size_t>(n))};
  LinkFriction* lf = link_friction ? &lf_store : nullptr;
  const int w = lf ? lf->per_joint() : 0;
  const Eigen::Index cols = link_columns(n, lf);
  const Eigen::VectorXd pi0 = model_params(initial);
  Eigen::VectorXd theta0(cols);
  theta0.head(10 * n) = pi0;
  if (lf) {
    for (int j = 0; j < n; ++j) {
      const model::JointCalibration& jc = s.calibration.joints[static_cast<std::size_t>(j)];
      const std::vector<double> c = lf->start(j, jc);
      for (int i = 0; i < w; ++i)
        theta0(10 * n + w * j + i) = jc.friction_link_share * c[static_cast<std::size_t>(i)];
    }
  }
  const LinkFriction lf0 = lf_store;  // the initial shape, for the report
  std::vector<std::array<double, 2>> shape_sd(static_cast<std::size_t>(n), {kNaN, kNaN});
  const bool physical = o.inertial_mode == InertialMode::physical;
  const std::vector<std::string> names = column_names(initial, lf);
  bool start_consistent = true;
  for (int i = 0; i < n; ++i)
    start_consistent = start_consistent && consistent(pi0.segment<10>(10 * i));
  if (physical && !start_consistent) {
    s.warnings.push_back(
        "the initial inertias are not all physically consistent: the physical "
        "parameterization cannot hold the identified links to consistency");
  }
  // A coefficient bounded below by 0 (Coulomb, viscous, phi1, stribeck_torque; not the offset).
  auto nonnegative = [&](Eigen::Index c) {
    return c >= 10 * n && (c - 10 * n) % w != lf->offset_index();
  };

  RowMatrix weights;
  Eigen::VectorXd theta = theta0;
  ceres::Solver::Summary cs;
  bool lin_inconsistent = false;
  // Rounds: a linear solve with the shape held, then the shape refitted with the inertial part
  // held, until the shape settles; the last round's linear solve is the result.
  const bool shaped = lf && lf->shaped();
  bool settled = !shaped;
  s.link_friction_rounds = 0;
  std::vector<std::vector<std::array<double, 2>>> history;  // the shapes of the last rounds
  for (int round = 0;; ++round) {
    const bool final_round = settled || round >= kMaxShapeRounds;
    for (int pass = 0; pass < st.passes; ++pass) {
      const Normal ne = accumulate(initial, p, lf, weights.size() == 0 ? nullptr : &weights);
      // Column scaling: parameters of different units (kg, kg m, kg m^2, Nm, Nm s/rad).
      const Eigen::VectorXd d = ne.ata.diagonal().cwiseMax(0.0).cwiseSqrt();
      const double dmax = d.maxCoeff();
      Eigen::VectorXd dinv(cols);
      for (Eigen::Index c = 0; c < cols; ++c) dinv(c) = d(c) > 1e-12 * dmax ? 1.0 / d(c) : 0.0;
      const Eigen::MatrixXd scaled = dinv.asDiagonal() * ne.ata * dinv.asDiagonal();
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(scaled);
      const Eigen::VectorXd ev = es.eigenvalues();
      const double lmax = ev.maxCoeff();
      // Compressed data term |R theta - z|^2 (R^T R = A^T A) from the scaled decomposition, whose
      // round-off null space sits at ~1e-8 of the largest singular value, below the rank tolerance.
      Eigen::MatrixXd r(cols, cols);
      Eigen::VectorXd z(cols);
      const Eigen::VectorXd vtb = es.eigenvectors().transpose() * (dinv.asDiagonal() * ne.atb);
      double ev_min = lmax;
      for (Eigen::Index k = 0; k < cols; ++k) {
        const double l = ev(k) > 1e-15 * lmax ? ev(k) : 0.0;
        const double sl = std::sqrt(l);
        r.row(k) = sl * es.eigenvectors().col(k).transpose() * d.asDiagonal();
        z(k) = l > 0.0 ? vtb(k) / sl : 0.0;
        if (ev(k) > kBaseRankTolerance * kBaseRankTolerance * lmax)
          ev_min = std::min(ev_min, ev(k));
      }
      const BaseParameters base = base_parameters(r);
      s.base_rank = base.rank;
      s.inertial_params = static_cast<int>(cols);
      s.condition_number = std::sqrt(lmax / ev_min);
      // Independent: the base parameters' leading columns (without the friction of joints that
      // never move, and without the inertial ones when only friction is identified). The linear
      // optimum moves them alone and holds every other parameter at its initial value.
      auto wanted = [&](int c) {
        const bool is_friction = c >= 10 * n;
        if (is_friction && !moves[static_cast<std::size_t>((c - 10 * n) / w)]) return false;
        return is_friction || o.inertial;
      };
      std::vector<int> indep;
      for (int c : base.independent) {
        if (wanted(c)) indep.push_back(c);
      }
      std::sort(indep.begin(), indep.end());
      auto columns = [&](const std::vector<int>& set) {
        Eigen::MatrixXd j(cols, static_cast<Eigen::Index>(set.size()));
        for (std::size_t k = 0; k < set.size(); ++k)
          j.col(static_cast<Eigen::Index>(k)) = r.col(set[k]) * dinv(set[k]);
        return j;
      };
      auto offset_of = [&](const std::vector<int>& set) {
        Eigen::VectorXd held = theta0;
        for (int c : set) held(c) = 0.0;
        return Eigen::VectorXd(r * held - z);
      };
      const Eigen::MatrixXd jac_i = columns(indep);
      Eigen::VectorXd t_lin = theta0;
      if (!indep.empty()) {
        const Eigen::VectorXd x_lin =
            (jac_i.transpose() * jac_i).ldlt().solve(-jac_i.transpose() * offset_of(indep));
        for (std::size_t k = 0; k < indep.size(); ++k)
          t_lin(indep[k]) = x_lin(static_cast<Eigen::Index>(k)) * dinv(indep[k]);
      }
      bool admissible = true;
      for (int i = 0; i < n && physical && start_consistent; ++i)
        admissible = admissible && consistent(t_lin.segment<10>(10 * i));
      if (pass == 0) lin_inconsistent = !admissible;
      std::vector<int> free = indep;
      std::vector<bool> is_free(static_cast<std::size_t>(cols), false);
      for (int c : indep) is_free[static_cast<std::size_t>(c)] = true;
      const auto nf = static_cast<Eigen::Index>(free.size());
      const Eigen::MatrixXd& jac = jac_i;
      const Eigen::VectorXd offset = offset_of(free);
      const Eigen::VectorXd& start = t_lin;
      Eigen::VectorXd x(nf);
      for (Eigen::Index k = 0; k < nf; ++k) {
        const int c = free[static_cast<std::size_t>(k)];
        double v = start(c);
        // Coulomb, viscous, phi1 >= 0: a start outside the bounds is moved onto them.
        if (nonnegative(c)) v = std::max(v, 0.0);
        x(k) = v * d(c);
      }
      ceres::Problem problem;
      if (nf > 0) {
        problem.AddResidualBlock(new BaseCost(jac, offset, &free, &dinv, theta0, n, false), nullptr,
                                 x.data());
        for (Eigen::Index k = 0; k < nf; ++k) {
          const int c = free[static_cast<std::size_t>(k)];
          if (nonnegative(c)) problem.SetParameterLowerBound(x.data(), static_cast<int>(k), 0.0);
        }
        ceres::Solve(solver_options(o), &problem, &cs);
      }
      st.solved();
      theta = theta0;
      for (Eigen::Index k = 0; k < nf; ++k)
        theta(free[static_cast<std::size_t>(k)]) = x(k) * dinv(free[static_cast<std::size_t>(k)]);
      // Only the final round's links are kept; consistency moves no predicted torque, so the
      // shape refit of an earlier round does not need it.
      if (!admissible && final_round)
        restore_consistency(theta, theta0, ne.ata, d, dinv, n, wanted, lmax, s);
      if (pass + 1 < st.passes) {
        const RowMatrix res = link_residuals(initial, p, lf, theta);
        weights.resize(res.rows(), res.cols());
        for (Eigen::Index k = 0; k < res.rows(); ++k) {
          for (int j = 0; j < n; ++j) weights(k, j) = loss_weight(st.loss.get(), res(k, j));
        }
        continue;
      }
      if (!final_round) {
        settled = refit_shape(st, p, *lf, theta, weights.size() == 0 ? nullptr : &weights,
                              shape_sd) < kShapeTolerance;
        history.push_back(lf->shape);
        if (!settled && history.size() == 3) {
          extrapolate(history, *lf);
          history.clear();
        }
        s.link_friction_rounds = round + 1;
        break;
      }
      // Last pass: figures, standard deviations (the free parameters' covariance of the linear
      // problem, scaled by the residual variance with the filter's effective sample count: after
      // a low-pass at fc, samples 1 / (2 fc) apart are what is independent), base parameters.
      s.inertial_iterations = nf > 0 ? static_cast<int>(cs.iterations.size()) : 0;
      s.inertial_termination = nf > 0 ? cs.BriefReport() : "nothing to identify";
      if (nf > 0 && cs.termination_type != ceres::CONVERGENCE) st.all_converged = false;
      const RowMatrix res = link_residuals(initial, p, lf, theta);
      // The initial prediction: the start's coefficients with the start's shape.
      s.tau_rms_initial =
          rms_cols(link_residuals(initial, p, link_friction ? &lf0 : nullptr, theta0));
      s.tau_rms_final = rms_cols(res);
      const double n_eff = std::max(
          1.0, static_cast<double>(res.size()) * std::min(1.0, 2.0 * o.filter.cutoff_hz * p.h));
      const double sigma2 = res.squaredNorm() / std::max(1.0, n_eff - static_cast<double>(nf));
      const double scale = sigma2 * n_eff / static_cast<double>(res.size());
      // Only the independent parameters have a standard deviation (the dependent ones are not
      // determined by the data): theirs with the dependent ones held.
      const auto ni = static_cast<Eigen::Index>(indep.size());
      Eigen::MatrixXd cov_x = Eigen::MatrixXd::Zero(ni, ni);
      if (ni > 0) {
        cov_x = (jac_i.transpose() * jac_i).ldlt().solve(Eigen::MatrixXd::Identity(ni, ni)) * scale;
      }
      Eigen::VectorXd sd = Eigen::VectorXd::Constant(cols, kNaN);
      for (Eigen::Index k = 0; k < ni; ++k) {
        const int c = indep[static_cast<std::size_t>(k)];
        sd(c) = std::sqrt(std::max(0.0, cov_x(k, k))) * dinv(c);
      }
      for (Eigen::Index c = 0; c < cols; ++c) {
        if (c < 10 * n && !o.inertial) continue;
        if (c >= 10 * n && !moves[static_cast<std::size_t>((c - 10 * n) / w)]) continue;
        s.parameters.push_back({names[static_cast<std::size_t>(c)], theta0(c), theta(c), sd(c)});
        // After a joint's last coefficient, its shape parameters (not columns of the regression).
        if (c >= 10 * n && (c - 10 * n) % w == w - 1) {
          const int j = static_cast<int>((c - 10 * n) / w);
          const auto init = shape_of(lf0, j), now = shape_of(*lf, j);
          for (std::size_t k = 0; k < now.size(); ++k) {
            s.parameters.push_back({joint_name(initial, j) + ".link_" + now[k].first,
                                    init[k].second, now[k].second,
                                    shape_sd[static_cast<std::size_t>(j)][k]});
          }
        }
      }
      s.base_map = base.map;
      s.base_parameters.clear();
      for (int k = 0; k < base.rank; ++k) {
        const int c = base.independent[static_cast<std::size_t>(k)];
        s.base_parameters.push_back(
            {names[static_cast<std::size_t>(c)], base_parameter_text(base, k, names),
             base.map.row(k) * theta0, base.map.row(k) * theta,
             is_free[static_cast<std::size_t>(c)] ? sd(c) : kNaN,
             d(c) / std::sqrt(std::max(1.0, static_cast<double>(res.size())))});
      }
    }
    if (final_round) break;
  }
  // Rounds not needed count as done (progress counts the link side's possible solves ahead).
  if (shaped) st.skip(std::int64_t{st.passes} * (kMaxShapeRounds - s.link_friction_rounds));
  if (shaped && !settled) {
    st.all_converged = false;
    s.warnings.push_back("the link-side friction's shape did not settle in " +
                         std::to_string(kMaxShapeRounds) + " rounds");
  }
  if (lin_inconsistent) {
    s.warnings.push_back(
        "the base-parameter optimum with the unidentifiable directions at their initial values "
        "has a physically inconsistent link: those directions moved as far as consistency "
        "needed (the parameters no torque depends on stay at their initial values)");
  }
  bool links_kept = false;
  if (o.inertial) {
    s.inertial_done = true;
    if (s.base_rank < static_cast<int>(cols)) {
      s.warnings.push_back(std::to_string(cols - s.base_rank) + " of " + std::to_string(cols) +
                           " parameter directions are not identifiable from these logs (rank " +
                           std::to_string(s.base_rank) +
                           "); their dependent parameters keep their initial values exactly");
    }
    // Parameters no sample depends on at all.
    const Normal ne = accumulate(initial, p, nullptr, nullptr);
    const double dmax = ne.ata.diagonal().maxCoeff();
    std::string none;
    for (Eigen::Index c = 0; c < 10 * n; ++c) {
      if (ne.ata(c, c) <= 1e-20 * dmax)
        none += (none.empty() ? "" : ", ") + names[static_cast<std::size_t>(c)];
    }
    if (!none.empty())
      s.warnings.push_back("not identifiable (no torque depends on them): " + none);
    std::vector<model::LinkInertial> links;
    std::string inconsistent;
    for (int i = 0; i < n; ++i) {
      const LinkParams pi = theta.segment<10>(10 * i);
      const std::string name = initial.link_names()[static_cast<std::size_t>(i)];
      if (!consistent(pi)) {
        inconsistent += (inconsistent.empty() ? "" : ", ") + name;
        continue;
      }
      links.push_back(from_params(pi, name));
    }
    if (inconsistent.empty()) {
      s.calibration.links = std::move(links);
    } else {
      // The unconstrained (base) solution predicts the torques, but a calibration must hold
      // physical links: its parameters are reported, the calibration keeps the initial links.
      links_kept = true;
      s.warnings.push_back(
          "the identified parameters are not physically consistent for " + inconsistent +
          "; they are reported, the calibration keeps the initial inertias" +
          (physical ? "" : " (use the physical parameterization to write identified links)"));
    }
  }
  // A link-side friction fitted together with links that could not be written belongs to them:
  // it is not written either.
  if (link_friction && links_kept) {
    s.warnings.push_back("the link-side friction fitted with them is not written either");
  }
  if (link_friction && !links_kept) {
    s.friction_done = true;
    for (int j = 0; j < n; ++j) {
      auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
      if (!moves[static_cast<std::size_t>(j)]) continue;
      // The columns are the link-side friction share x the curve: the curve is them / share
      // (the split of the start is kept); a start with no link share gets it all.
      double share = jc.friction_link_share;
      if (share == 0.0) {
        share = 1.0;
        s.warnings.push_back("joint " + std::to_string(j + 1) + " '" + jc.name +
                             "': friction fitted on the link side although its link_share was 0; "
                             "written with link_share 1");
      }
      jc.friction_link_share = share;
      double c[4];
      for (int i = 0; i < w; ++i) c[i] = theta(10 * n + w * j + i) / share;
      lf->write(j, c, jc);
    }
  }
}

}  // namespace dteach::identification::detail
