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
#include <cmath>
#include <string>
#include <vector>

#include "dteach/identification/base_parameters.hpp"
#include "dteach/identification/regressor.hpp"
#include "identify_problem.hpp"
#include "identify_stages.hpp"

namespace dteach::identification::detail {

namespace {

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

std::vector<std::string> column_names(const model::RobotModel& m, bool link_friction) {
  std::vector<std::string> names;
  for (const std::string& l : m.link_names()) {
    for (const char* k : link_param_names()) names.push_back(l + "." + k);
  }
  if (link_friction) {
    for (int j = 0; j < m.dof(); ++j) {
      for (const char* k : {"coulomb", "viscous", "offset"})
        names.push_back(joint_name(m, j) + ".link_" + k);
    }
  }
  return names;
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

  const Eigen::Index cols = link_columns(n, link_friction);
  const Eigen::VectorXd pi0 = model_params(initial);
  Eigen::VectorXd theta0(cols);
  theta0.head(10 * n) = pi0;
  if (link_friction) {
    const Eigen::VectorXd f = link_friction_theta(s.calibration);
    for (int j = 0; j < n; ++j) {
      const double share = s.calibration.joints[static_cast<std::size_t>(j)].friction_link_share;
      theta0.segment<3>(10 * n + 3 * j) = share * f.segment<3>(3 * j);
    }
  }
  const bool physical = o.inertial_mode == InertialMode::physical;
  const std::vector<std::string> names = column_names(initial, link_friction);
  bool start_consistent = true;
  for (int i = 0; i < n; ++i) start_consistent = start_consistent && consistent(pi0.segment<10>(10 * i));
  if (physical && !start_consistent) {
    s.warnings.push_back("the initial inertias are not all physically consistent: the physical "
                         "parameterization cannot hold the identified links to consistency");
  }

  RowMatrix weights;
  Eigen::VectorXd theta = theta0;
  ceres::Solver::Summary cs;
  bool lin_inconsistent = false;
  for (int pass = 0; pass < st.passes; ++pass) {
    const Normal ne = accumulate(initial, p, link_friction, pass == 0 ? nullptr : &weights);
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
      if (ev(k) > kBaseRankTolerance * kBaseRankTolerance * lmax) ev_min = std::min(ev_min, ev(k));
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
      if (is_friction && !moves[static_cast<std::size_t>((c - 10 * n) / 3)]) return false;
      return is_friction || o.inertial;
    };
    std::vector<int> indep;
    for (int c : base.independent) {
      if (wanted(c)) indep.push_back(c);
    }
    std::sort(indep.begin(), indep.end());
    auto columns = [&](const std::vector<int>& set) {
      Eigen::MatrixXd j(cols, static_cast<Eigen::Index>(set.size()));
      for (std::size_t k = 0; k < set.size(); ++k) j.col(static_cast<Eigen::Index>(k)) = r.col(set[k]) * dinv(set[k]);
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
      // Coulomb and viscous >= 0: a start outside the bounds is moved onto them.
      if (c >= 10 * n && (c - 10 * n) % 3 != 2) v = std::max(v, 0.0);
      x(k) = v * d(c);
    }
    ceres::Problem problem;
    if (nf > 0) {
      problem.AddResidualBlock(
          new BaseCost(jac, offset, &free, &dinv, theta0, n, false),
          nullptr, x.data());
      for (Eigen::Index k = 0; k < nf; ++k) {
        const int c = free[static_cast<std::size_t>(k)];
        if (c >= 10 * n && (c - 10 * n) % 3 != 2)
          problem.SetParameterLowerBound(x.data(), static_cast<int>(k), 0.0);
      }
      ceres::Solve(solver_options(o), &problem, &cs);
    }
    st.solved();
    theta = theta0;
    for (Eigen::Index k = 0; k < nf; ++k)
      theta(free[static_cast<std::size_t>(k)]) = x(k) * dinv(free[static_cast<std::size_t>(k)]);
    if (!admissible) restore_consistency(theta, theta0, ne.ata, d, dinv, n, wanted, lmax, s);
    if (pass + 1 < st.passes) {
      const RowMatrix res = link_residuals(initial, p, link_friction, theta);
      weights.resize(res.rows(), res.cols());
      for (Eigen::Index k = 0; k < res.rows(); ++k) {
        for (int j = 0; j < n; ++j) weights(k, j) = loss_weight(st.loss.get(), res(k, j));
      }
      continue;
    }
    // Last pass: figures, standard deviations (the free parameters' covariance of the linear
    // problem, scaled by the residual variance with the filter's effective sample count: after
    // a low-pass at fc, samples 1 / (2 fc) apart are what is independent), base parameters.
    s.inertial_iterations = nf > 0 ? static_cast<int>(cs.iterations.size()) : 0;
    s.inertial_termination = nf > 0 ? cs.BriefReport() : "nothing to identify";
    if (nf > 0 && cs.termination_type != ceres::CONVERGENCE) st.all_converged = false;
    const RowMatrix res = link_residuals(initial, p, link_friction, theta);
    s.tau_rms_initial = rms_cols(link_residuals(initial, p, link_friction, theta0));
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
      if (c >= 10 * n && !moves[static_cast<std::size_t>((c - 10 * n) / 3)]) continue;
      s.parameters.push_back({names[static_cast<std::size_t>(c)], theta0(c), theta(c), sd(c)});
    }
    s.base_map = base.map;
    s.base_parameters.clear();
    for (int k = 0; k < base.rank; ++k) {
      const int c = base.independent[static_cast<std::size_t>(k)];
      s.base_parameters.push_back({names[static_cast<std::size_t>(c)],
                                   base_parameter_text(base, k, names), base.map.row(k) * theta0,
                                   base.map.row(k) * theta,
                                   is_free[static_cast<std::size_t>(c)] ? sd(c) : kNaN,
                                   d(c) / std::sqrt(std::max(1.0, static_cast<double>(res.size())))});
    }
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
    const Normal ne = accumulate(initial, p, false, nullptr);
    const double dmax = ne.ata.diagonal().maxCoeff();
    std::string none;
    for (Eigen::Index c = 0; c < 10 * n; ++c) {
      if (ne.ata(c, c) <= 1e-20 * dmax) none += (none.empty() ? "" : ", ") + names[static_cast<std::size_t>(c)];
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
      jc.phi1 = jc.phi2 = jc.phi3 = jc.stribeck_torque = 0.0;
      jc.coulomb = theta(10 * n + 3 * j) / share;
      jc.viscous = theta(10 * n + 3 * j + 1) / share;
      jc.offset = theta(10 * n + 3 * j + 2) / share;
    }
  }
}

}  // namespace dteach::identification::detail
