// Identification with Ceres: inertial (log-Cholesky pseudo-inertia), friction + motor inertia,
// elasticity; summaries and held-out evaluation (docs/identification.md).
#include "dteach/identification/identify.hpp"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/estimator/estimator.hpp"
#include "dteach/identification/regressor.hpp"
#include "identify_data.hpp"

namespace dteach::identification {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

std::string num(double v) { return format_shortest(v); }

[[noreturn]] void bad_option(const char* field, double v, const std::string& rule) {
  throw ConfigError(std::string("identify option ") + field + " = " + num(v) + ": " + rule);
}

// ------------------------------------------------------------------ log-Cholesky parameterization
// Rucker & Wensing, "Smooth Parameterization of Rigid-Body Inertia", IEEE RA-L 7(2), 2022: the
// pseudo-inertia J = [[Sigma, h], [h^T, m]] (Sigma = tr(I)/2 1 - I, I about the link origin) is
// positive definite iff the link is physically consistent (m > 0, I_c positive definite and the
// triangle inequalities); J = U U^T with U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2],
// [0, 0, e^d3, t3], [0, 0, 0, 1]] covers exactly those J with 10 unconstrained numbers
// x = (alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3).
template <class T>
void log_cholesky_to_params(const T* x, T* p) {
  using std::exp;
  const T e = exp(x[0]);
  T u[4][4] = {};
  u[0][0] = e * exp(x[1]);
  u[1][1] = e * exp(x[2]);
  u[2][2] = e * exp(x[3]);
  u[0][1] = e * x[4];
  u[1][2] = e * x[5];
  u[0][2] = e * x[6];
  u[0][3] = e * x[7];
  u[1][3] = e * x[8];
  u[2][3] = e * x[9];
  u[3][3] = e;
  T j[4][4];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      T s = T(0.0);
      for (int k = std::max(r, c); k < 4; ++k) s += u[r][k] * u[c][k];
      j[r][c] = s;
    }
  }
  const T tr = j[0][0] + j[1][1] + j[2][2];
  p[0] = j[3][3];
  p[1] = j[0][3];
  p[2] = j[1][3];
  p[3] = j[2][3];
  p[4] = tr - j[0][0];  // Ixx = tr(Sigma) - Sigma_xx
  p[5] = -j[0][1];
  p[6] = -j[0][2];
  p[7] = tr - j[1][1];
  p[8] = -j[1][2];
  p[9] = tr - j[2][2];
}

Eigen::Matrix4d pseudo_inertia(const LinkParams& p) {
  Eigen::Matrix3d io;
  io << p(4), p(5), p(6), p(5), p(7), p(8), p(6), p(8), p(9);
  Eigen::Matrix4d j = Eigen::Matrix4d::Zero();
  j.topLeftCorner<3, 3>() = 0.5 * io.trace() * Eigen::Matrix3d::Identity() - io;
  j.block<3, 1>(0, 3) = p.segment<3>(1);
  j.block<1, 3>(3, 0) = p.segment<3>(1).transpose();
  j(3, 3) = p(0);
  return j;
}

// Inverse map; `projected` is set when J had to be lifted to positive definite first.
Eigen::Matrix<double, 10, 1> params_to_log_cholesky(const LinkParams& p, bool& projected) {
  Eigen::Matrix4d j = pseudo_inertia(p);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(j);
  const double floor = 1e-6 * std::max(es.eigenvalues().maxCoeff(), 1e-9);
  projected = es.eigenvalues().minCoeff() < floor;
  if (projected) {
    Eigen::Vector4d ev = es.eigenvalues().cwiseMax(floor);
    j = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  }
  // J = U U^T with U upper triangular: Cholesky of the index-reversed matrix.
  Eigen::Matrix4d rev = j.reverse();
  Eigen::Matrix4d l = Eigen::LLT<Eigen::Matrix4d>(rev).matrixL();
  Eigen::Matrix4d u = l.reverse();
  const double e = u(3, 3);
  Eigen::Matrix<double, 10, 1> x;
  x << std::log(e), std::log(u(0, 0) / e), std::log(u(1, 1) / e), std::log(u(2, 2) / e),
      u(0, 1) / e, u(1, 2) / e, u(0, 2) / e, u(0, 3) / e, u(1, 3) / e, u(2, 3) / e;
  return x;
}

// p(x) and dp/dx (10 x 10) by forward-mode automatic differentiation.
void map_with_jacobian(const double* x, double* p, double* jac_row_major) {
  using Jet = ceres::Jet<double, 10>;
  Jet xj[10], pj[10];
  for (int i = 0; i < 10; ++i) xj[i] = Jet(x[i], i);
  log_cholesky_to_params(xj, pj);
  for (int r = 0; r < 10; ++r) {
    p[r] = pj[r].a;
    if (jac_row_major) {
      for (int c = 0; c < 10; ++c) jac_row_major[10 * r + c] = pj[r].v[c];
    }
  }
}

// ------------------------------------------------------------------ inertial data term
// The least-squares data term sum_k |Y_k pi + F_k f - tau_k|^2 compressed exactly into
// |R theta - z|^2 + const (R^T R = A^T A for the stacked regressor A, z = R^-T A^T tau on the
// range of A), theta = (pi(x_1..x_n), f).
class CompressedCost : public ceres::CostFunction {
 public:
  CompressedCost(Eigen::MatrixXd r, Eigen::VectorXd z, int links, int friction_blocks,
                 bool physical)
      : r_(std::move(r)),
        z_(std::move(z)),
        links_(links),
        fric_(friction_blocks),
        physical_(physical) {
    set_num_residuals(static_cast<int>(z_.size()));
    for (int i = 0; i < links_; ++i) mutable_parameter_block_sizes()->push_back(10);
    for (int j = 0; j < fric_; ++j) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    const Eigen::Index n = z_.size();
    // A trial step far outside any physical scale (e^40) is refused: Ceres shrinks the step.
    if (physical_) {
      for (int i = 0; i < links_; ++i) {
        for (int k = 0; k < 4; ++k) {
          if (!(std::abs(x[i][k]) < 40.0)) return false;
        }
      }
    }
    Eigen::VectorXd theta(r_.cols());
    std::vector<Eigen::Matrix<double, 10, 10, Eigen::RowMajor>> dmap(
        static_cast<std::size_t>(links_));
    for (int i = 0; i < links_; ++i) {
      if (physical_) {
        map_with_jacobian(x[i], theta.data() + 10 * i, dmap[static_cast<std::size_t>(i)].data());
      } else {
        for (int k = 0; k < 10; ++k) theta(10 * i + k) = x[i][k];
        dmap[static_cast<std::size_t>(i)].setIdentity();
      }
    }
    for (int j = 0; j < fric_; ++j) {
      for (int k = 0; k < 3; ++k) theta(10 * links_ + 3 * j + k) = x[links_ + j][k];
    }
    Eigen::Map<Eigen::VectorXd>(residuals, n) = r_ * theta - z_;
    if (!jacobians) return true;
    for (int i = 0; i < links_; ++i) {
      if (!jacobians[i]) continue;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 10, Eigen::RowMajor>>(jacobians[i], n, 10) =
          r_.middleCols(10 * i, 10) * dmap[static_cast<std::size_t>(i)];
    }
    for (int j = 0; j < fric_; ++j) {
      if (!jacobians[links_ + j]) continue;
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
          jacobians[links_ + j], n, 3) = r_.middleCols(10 * links_ + 3 * j, 3);
    }
    return true;
  }

 private:
  Eigen::MatrixXd r_;
  Eigen::VectorXd z_;
  int links_, fric_;
  bool physical_;
};

// sqrt(w) (pi(x) - pi0): keeps the directions the data cannot see at the initial values.
struct PriorCost {
  PriorCost(LinkParams p0, LinkParams w, bool physical) : p0_(p0), w_(w), physical_(physical) {}
  template <class T>
  bool operator()(const T* x, T* r) const {
    T p[10];
    if (physical_) {
      log_cholesky_to_params(x, p);
    } else {
      for (int k = 0; k < 10; ++k) p[k] = x[k];
    }
    for (int k = 0; k < 10; ++k) r[k] = T(w_(k)) * (p[k] - T(p0_(k)));
    return true;
  }
  LinkParams p0_, w_;
  bool physical_;
};

// ------------------------------------------------------------------ friction models
int friction_size(FrictionModel m) {
  switch (m) {
    case FrictionModel::sigmoid:
      return 3;  // phi1, phi2, phi3 (offset kept: tau_f(0) = 0 by construction)
    case FrictionModel::coulomb_viscous:
      return 3;  // coulomb, viscous, offset
    case FrictionModel::stribeck:
      return 5;  // coulomb, viscous, offset, stribeck_torque, stribeck_velocity
  }
  return 3;
}

std::vector<std::string> friction_names(FrictionModel m) {
  switch (m) {
    case FrictionModel::sigmoid:
      return {"phi1", "phi2", "phi3"};
    case FrictionModel::coulomb_viscous:
      return {"coulomb", "viscous", "offset"};
    case FrictionModel::stribeck:
      return {"coulomb", "viscous", "offset", "stribeck_torque", "stribeck_velocity"};
  }
  return {};
}

std::vector<double> friction_values(FrictionModel m, const model::JointCalibration& j) {
  switch (m) {
    case FrictionModel::sigmoid:
      return {j.phi1, j.phi2, j.phi3};
    case FrictionModel::coulomb_viscous:
      return {j.coulomb, j.viscous, j.offset};
    case FrictionModel::stribeck:
      return {j.coulomb, j.viscous, j.offset, j.stribeck_torque, j.stribeck_velocity};
  }
  return {};
}

void set_friction(FrictionModel m, const double* f, model::JointCalibration& j) {
  if (m == FrictionModel::sigmoid) {
    j.phi1 = f[0];
    j.phi2 = f[1];
    j.phi3 = f[2];
    j.coulomb = j.viscous = j.stribeck_torque = 0.0;
  } else {
    j.phi1 = j.phi2 = j.phi3 = 0.0;
    j.coulomb = f[0];
    j.viscous = f[1];
    j.offset = f[2];
    j.stribeck_torque = 0.0;
    if (m == FrictionModel::stribeck) {
      j.stribeck_torque = f[3];
      j.stribeck_velocity = f[4];
    }
  }
}

// A friction start that the chosen model can move from: a sigmoid calibration fitted with a
// Coulomb model starts at its high-speed torque, and the other way round.
std::vector<double> friction_start(FrictionModel m, const model::JointCalibration& j) {
  std::vector<double> f = friction_values(m, j);
  if (m == FrictionModel::sigmoid && !(j.phi1 > 0.0)) {
    const double c = std::max(j.coulomb + j.stribeck_torque, 0.1);
    f = {2.0 * c, 10.0, 0.0};
  } else if (m != FrictionModel::sigmoid && j.phi1 > 0.0) {
    f[0] = 0.5 * j.phi1;
    f[1] = 0.0;
    f[2] = 0.0;
    if (m == FrictionModel::stribeck) {
      f[3] = 0.1 * j.phi1;
      f[4] = 0.1;
    }
  }
  if (m == FrictionModel::stribeck && !(f[4] > 0.0)) f[4] = 0.1;
  return f;
}

// Motor side, one joint: r_k = sqrt(w_k) (B ddtheta_k + tau_f(dtheta_k) - (tau_m - tau_J)_k).
class MotorCost : public ceres::CostFunction {
 public:
  MotorCost(const Eigen::VectorXd* acc, const Eigen::VectorXd* vel, const Eigen::VectorXd* rhs,
            const Eigen::VectorXd* sw, FrictionModel m)
      : acc_(acc), vel_(vel), rhs_(rhs), sw_(sw), m_(m) {
    set_num_residuals(static_cast<int>(acc->size()));
    mutable_parameter_block_sizes()->push_back(1);
    mutable_parameter_block_sizes()->push_back(friction_size(m));
  }
  bool Evaluate(double const* const* x, double* res, double** jac) const override {
    const double b = x[0][0];
    const double* f = x[1];
    const Eigen::Index n = acc_->size();
    const int nf = friction_size(m_);
    for (Eigen::Index k = 0; k < n; ++k) {
      const double v = (*vel_)(k);
      const double s = (*sw_)(k);
      double tf = 0.0;
      double d[5] = {0, 0, 0, 0, 0};
      if (m_ == FrictionModel::sigmoid) {
        const double e1 = std::exp(-f[1] * (v + f[2]));
        const double e0 = std::exp(-f[1] * f[2]);
        const double s1 = 1.0 / (1.0 + e1), s0 = 1.0 / (1.0 + e0);
        tf = f[0] * (s1 - s0);
        d[0] = s1 - s0;
        d[1] = f[0] * (s1 * s1 * e1 * (v + f[2]) - s0 * s0 * e0 * f[2]);
        d[2] = f[0] * f[1] * (s1 * s1 * e1 - s0 * s0 * e0);
      } else {
        const double sg = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
        tf = f[0] * sg + f[1] * v + f[2];
        d[0] = sg;
        d[1] = v;
        d[2] = 1.0;
        if (m_ == FrictionModel::stribeck) {
          const double r = v / f[4];
          const double g = std::exp(-r * r);
          tf += f[3] * g * sg;
          d[3] = g * sg;
          d[4] = f[3] * g * sg * 2.0 * r * r / f[4];
        }
      }
      res[k] = s * (b * (*acc_)(k) + tf - (*rhs_)(k));
      if (jac) {
        if (jac[0]) jac[0][k] = s * (*acc_)(k);
        if (jac[1]) {
          for (int c = 0; c < nf; ++c) jac[1][nf * k + c] = s * d[c];
        }
      }
    }
    return true;
  }

 private:
  const Eigen::VectorXd *acc_, *vel_, *rhs_, *sw_;
  FrictionModel m_;
};

// Joint, one joint: r_k = K dq_k + D ddq_k + c - tau_k (deflection, its rate, sensor offset).
class JointCost : public ceres::SizedCostFunction<ceres::DYNAMIC, 3> {
 public:
  JointCost(const Eigen::VectorXd* def, const Eigen::VectorXd* rate, const Eigen::VectorXd* tau)
      : def_(def), rate_(rate), tau_(tau) {
    set_num_residuals(static_cast<int>(def->size()));
  }
  bool Evaluate(double const* const* x, double* res, double** jac) const override {
    const double* p = x[0];
    for (Eigen::Index k = 0; k < def_->size(); ++k) {
      // K is solved for in units of 1e3 Nm/rad to keep the columns comparable.
      res[k] = 1e3 * p[0] * (*def_)(k) + p[1] * (*rate_)(k) + p[2] - (*tau_)(k);
      if (jac && jac[0]) {
        jac[0][3 * k] = 1e3 * (*def_)(k);
        jac[0][3 * k + 1] = (*rate_)(k);
        jac[0][3 * k + 2] = 1.0;
      }
    }
    return true;
  }

 private:
  const Eigen::VectorXd *def_, *rate_, *tau_;
};

std::unique_ptr<ceres::LossFunction> make_loss(const IdentifyOptions& o) {
  switch (o.loss) {
    case RobustLoss::huber:
      return std::make_unique<ceres::HuberLoss>(o.loss_scale);
    case RobustLoss::cauchy:
      return std::make_unique<ceres::CauchyLoss>(o.loss_scale);
    case RobustLoss::none:
      break;
  }
  return nullptr;
}

// IRLS weight of a residual r under the loss: rho'(r^2) (1 without a loss).
double loss_weight(const ceres::LossFunction* loss, double r) {
  if (!loss) return 1.0;
  double rho[3];
  loss->Evaluate(r * r, rho);
  return rho[1];
}

ceres::Solver::Options solver_options(const IdentifyOptions& o) {
  ceres::Solver::Options s;
  s.linear_solver_type = ceres::DENSE_QR;
  s.max_num_iterations = o.max_iterations;
  s.num_threads = 1;  // bit-identical results whatever the machine
  s.function_tolerance = 1e-10;
  s.gradient_tolerance = 1e-14;
  s.parameter_tolerance = 1e-12;
  s.logging_type = ceres::SILENT;
  s.use_nonmonotonic_steps = true;  // long curved valleys of the exponential coordinates
  return s;
}

std::string joint_name(const model::RobotModel& m, int j) {
  return m.calibration().joints[static_cast<std::size_t>(j)].name;
}

// Accumulates A^T W A and A^T W tau of the link-side regression over the prepared samples;
// `weights` (samples x dof) empty = 1.
struct Normal {
  Eigen::MatrixXd ata;
  Eigen::VectorXd atb;
  double btb = 0.0;
};

Eigen::Index link_columns(int dof, bool link_friction) {
  return 10 * dof + (link_friction ? 3 * dof : 0);
}

void regressor_rows(Regressor& reg, const detail::Prepared& p, Eigen::Index k, bool link_friction,
                    RowMatrix& y) {
  const int n = p.dof;
  reg.compute(p.q.row(k).data(), p.dq.row(k).data(), p.ddq.row(k).data(), y.leftCols(10 * n));
  if (link_friction) {
    y.rightCols(3 * n).setZero();
    for (int j = 0; j < n; ++j) {
      const double v = p.dq(k, j);
      y(j, 10 * n + 3 * j) = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
      y(j, 10 * n + 3 * j + 1) = v;
      y(j, 10 * n + 3 * j + 2) = 1.0;
    }
  }
}

Normal accumulate(const model::RobotModel& m, const detail::Prepared& p, bool link_friction,
                  const RowMatrix* weights) {
  const int n = p.dof;
  const Eigen::Index cols = link_columns(n, link_friction);
  Regressor reg(m);
  Normal ne;
  ne.ata = Eigen::MatrixXd::Zero(cols, cols);
  ne.atb = Eigen::VectorXd::Zero(cols);
  constexpr Eigen::Index kBlock = 64;  // samples per rank update
  RowMatrix a(kBlock * n, cols), y(n, cols);
  Eigen::VectorXd b(kBlock * n);
  Eigen::Index rows = 0;
  auto flush = [&] {
    if (rows == 0) return;
    ne.ata.selfadjointView<Eigen::Lower>().rankUpdate(a.topRows(rows).transpose());
    ne.atb.noalias() += a.topRows(rows).transpose() * b.head(rows);
    ne.btb += b.head(rows).squaredNorm();
    rows = 0;
  };
  for (Eigen::Index k = 0; k < p.q.rows(); ++k) {
    regressor_rows(reg, p, k, link_friction, y);
    for (int j = 0; j < n; ++j) {
      const double s = weights ? std::sqrt((*weights)(k, j)) : 1.0;
      a.row(rows) = s * y.row(j);
      b(rows) = s * p.tau(k, j);
      ++rows;
    }
    if (rows == a.rows()) flush();
  }
  flush();
  ne.ata = ne.ata.selfadjointView<Eigen::Lower>();
  return ne;
}

// Per-joint residual tau - Y theta of the prepared samples (and the loss weights of them).
RowMatrix link_residuals(const model::RobotModel& m, const detail::Prepared& p, bool link_friction,
                         const Eigen::VectorXd& theta) {
  const int n = p.dof;
  Regressor reg(m);
  RowMatrix y(n, link_columns(n, link_friction));
  RowMatrix r(p.q.rows(), n);
  for (Eigen::Index k = 0; k < p.q.rows(); ++k) {
    regressor_rows(reg, p, k, link_friction, y);
    r.row(k) = (p.tau.row(k).transpose() - y * theta).transpose();
  }
  return r;
}

Eigen::VectorXd rms_cols(const RowMatrix& r) {
  if (r.rows() == 0) return Eigen::VectorXd::Zero(r.cols());
  return (r.colwise().squaredNorm() / static_cast<double>(r.rows())).cwiseSqrt().transpose();
}

Eigen::VectorXd link_friction_theta(const model::Calibration& c) {
  Eigen::VectorXd f(3 * static_cast<Eigen::Index>(c.joints.size()));
  for (std::size_t j = 0; j < c.joints.size(); ++j) {
    const auto& jc = c.joints[j];
    const auto k = static_cast<Eigen::Index>(3 * j);
    f(k) = jc.phi1 > 0.0 ? 0.0 : jc.coulomb;
    f(k + 1) = jc.phi1 > 0.0 ? 0.0 : jc.viscous;
    f(k + 2) = jc.offset;
  }
  return f;
}

RowMatrix motor_residuals(const model::RobotModel& m, const detail::Prepared& p) {
  RowMatrix r(p.q.rows(), p.dof);
  for (int j = 0; j < p.dof; ++j) {
    const auto& jc = m.calibration().joints[static_cast<std::size_t>(j)];
    for (Eigen::Index k = 0; k < p.q.rows(); ++k) {
      r(k, j) = p.tau_m(k, j) - p.tau(k, j) - jc.motor_inertia * p.ddtheta(k, j) -
                model::friction(jc, p.dtheta(k, j));
    }
  }
  return r;
}

FrictionSide resolve_side(const IdentifyOptions& o, bool has_motor) {
  if (o.friction_side != FrictionSide::automatic) return o.friction_side;
  return has_motor ? FrictionSide::motor : FrictionSide::link;
}

std::vector<double> noise_of(const model::RobotModel& m) {
  std::vector<double> s;
  for (const auto& j : m.calibration().joints) s.push_back(j.torque_noise);
  return s;
}

// Ratios of successive same-sign peaks of a ringing signal, starting at its largest peak, while
// the peaks stay above `floor`.
std::vector<double> peak_ratios(const Eigen::VectorXd& x, double floor) {
  std::vector<double> out;
  Eigen::Index k0 = 0;
  x.cwiseAbs().maxCoeff(&k0);
  const double sign = x(k0) >= 0.0 ? 1.0 : -1.0;
  double prev = std::abs(x(k0));
  if (prev < floor) return out;
  // Walk half-cycles: each run of samples with sign(x) == sign has one peak.
  Eigen::Index k = k0;
  while (k < x.size() && sign * x(k) > 0.0) ++k;
  while (k < x.size()) {
    while (k < x.size() && sign * x(k) <= 0.0) ++k;
    double peak = 0.0;
    while (k < x.size() && sign * x(k) > 0.0) peak = std::max(peak, sign * x(k++));
    if (k >= x.size() || peak < floor) break;
    out.push_back(peak / prev);
    prev = peak;
  }
  return out;
}

}  // namespace

void IdentifyOptions::validate() const {
  if (!inertial && !friction && !elasticity) {
    throw ConfigError(
        "identify options: nothing to identify (inertial, friction and elasticity are all off)");
  }
  filter.validate();
  if (!std::isfinite(label_margin_s) || label_margin_s < 0.0)
    bad_option("label_margin_s", label_margin_s, "must be a finite number >= 0 [s]");
  if (!std::isfinite(prior_weight) || prior_weight < 0.0)
    bad_option("prior_weight", prior_weight, "must be a finite number >= 0 [-]");
  if (!std::isfinite(loss_scale) || !(loss_scale > 0.0))
    bad_option("loss_scale", loss_scale, "must be a finite number > 0 [Nm]");
  if (max_iterations < 1) bad_option("max_iterations", max_iterations, "must be >= 1");
  if (!std::isfinite(min_range_rad) || !(min_range_rad > 0.0))
    bad_option("min_range_rad", min_range_rad, "must be a finite number > 0 [rad]");
  if (!std::isfinite(recognizer_a) || recognizer_a >= 1.0)
    bad_option("recognizer_a", recognizer_a, "must be < 1 (<= 0: Table 2's 0.99)");
}

IdentifySummary Identify(const IdentifyOptions& o, const model::RobotModel& initial,
                    std::span<const log::JointLog> logs) {
  o.validate();
  const int n = initial.dof();
  IdentifySummary s;
  s.calibration = initial.calibration();
  s.recognizer_a = o.recognizer_a > 0.0 ? o.recognizer_a : 0.99;
  // Motor logs are needed for elasticity and for friction when the side says motor.
  const bool need_motor = o.elasticity || (o.friction && o.friction_side == FrictionSide::motor);
  detail::Prepared p = detail::prepare(o, n, noise_of(initial), logs, need_motor, o.elasticity);
  s.warnings = p.warnings;
  s.samples = p.q.rows();
  s.rate_hz = 1.0 / p.h;
  const FrictionSide side = resolve_side(o, p.has_motor);
  s.friction_side = side;

  std::vector<bool> moves(static_cast<std::size_t>(n));
  int moving = 0;
  for (int j = 0; j < n; ++j) {
    moves[static_cast<std::size_t>(j)] = p.range(j) >= o.min_range_rad;
    moving += moves[static_cast<std::size_t>(j)] ? 1 : 0;
  }
  if ((o.inertial || o.friction) && moving == 0) {
    throw InputError("identify: no joint moves in the logs (every range < " + num(o.min_range_rad) +
                     " rad): a static log identifies at most the gravity terms, and no friction, "
                     "inertia or motor inertia; record an excitation (dteach synth excitation)");
  }
  if ((o.inertial || o.friction) && s.samples < 100) {
    throw InputError("identify: only " + std::to_string(s.samples) +
                     " contact-free samples after filtering (need >= 100)");
  }
  for (int j = 0; j < n; ++j) {
    if (moves[static_cast<std::size_t>(j)] || !(o.inertial || o.friction)) continue;
    s.warnings.push_back("joint " + std::to_string(j + 1) + " '" + joint_name(initial, j) +
                         "' never moves (range " + num(p.range(j)) + " rad): its friction" +
                         (side == FrictionSide::motor ? " and motor_inertia" : "") +
                         " cannot be identified and keep their initial values");
  }

  const std::unique_ptr<ceres::LossFunction> loss = make_loss(o);
  const int passes = loss ? 4 : 1;  // IRLS passes for a robust loss
  bool all_converged = true;

  // ---------------------------------------------------------------- inertial (+ link friction)
  const bool link_friction = o.friction && side == FrictionSide::link;
  if (o.inertial || link_friction) {
    const Eigen::Index cols = link_columns(n, link_friction);
    const Eigen::VectorXd pi0 = model_params(initial);
    Eigen::VectorXd theta0(cols);
    theta0.head(10 * n) = pi0;
    if (link_friction) theta0.tail(3 * n) = link_friction_theta(s.calibration);
    const bool physical = o.inertial_mode == InertialMode::physical;
    std::vector<Eigen::Matrix<double, 10, 1>> x(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      bool projected = false;
      const LinkParams pi = pi0.segment<10>(10 * i);
      x[static_cast<std::size_t>(i)] = physical ? params_to_log_cholesky(pi, projected) : pi;
      if (projected) {
        s.warnings.push_back("link '" + initial.link_names()[static_cast<std::size_t>(i)] +
                             "': the initial inertia is not physically consistent; started from "
                             "the nearest consistent one");
      }
    }
    // theta0 holds friction columns only with link friction (cols = 10 n otherwise).
    std::vector<std::array<double, 3>> f;
    if (link_friction) {
      f.resize(static_cast<std::size_t>(n));
      for (int j = 0; j < n; ++j) {
        for (int k = 0; k < 3; ++k)
          f[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)] = theta0(10 * n + 3 * j + k);
      }
    }
    RowMatrix weights;
    Eigen::VectorXd theta = theta0;
    ceres::Solver::Summary cs;
    for (int pass = 0; pass < passes; ++pass) {
      const Normal ne = accumulate(initial, p, link_friction, pass == 0 ? nullptr : &weights);
      // Column scaling for the rank and condition number: parameters of different units.
      Eigen::VectorXd d = ne.ata.diagonal().cwiseMax(0.0).cwiseSqrt();
      const double dmax = d.maxCoeff();
      Eigen::VectorXd dinv(cols);
      for (Eigen::Index c = 0; c < cols; ++c) dinv(c) = d(c) > 1e-12 * dmax ? 1.0 / d(c) : 0.0;
      const Eigen::MatrixXd scaled = dinv.asDiagonal() * ne.ata * dinv.asDiagonal();
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(scaled);
      const Eigen::VectorXd ev = es.eigenvalues();
      // Singular values below 1e-7 of the largest: not identifiable (floating-point null space
      // sits near 1e-8, the weakest identifiable direction of an excitation well above).
      const double tol = 1e-14 * ev.maxCoeff();
      int rank = 0;
      double ev_min = ev.maxCoeff();
      for (Eigen::Index k = 0; k < ev.size(); ++k) {
        if (ev(k) > tol) {
          ++rank;
          ev_min = std::min(ev_min, ev(k));
        }
      }
      s.base_rank = rank;
      s.inertial_params = static_cast<int>(cols);
      s.condition_number = std::sqrt(ev.maxCoeff() / ev_min);
      // Compressed data term from the unscaled eigen-decomposition of A^T A.
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eu(ne.ata);
      const Eigen::VectorXd lam = eu.eigenvalues();
      const double lmax = lam.maxCoeff();
      Eigen::MatrixXd r(cols, cols);
      Eigen::VectorXd z(cols);
      const Eigen::VectorXd vtb = eu.eigenvectors().transpose() * ne.atb;
      for (Eigen::Index k = 0; k < cols; ++k) {
        const double l = lam(k) > 1e-15 * lmax ? lam(k) : 0.0;
        const double sl = std::sqrt(l);
        r.row(k) = sl * eu.eigenvectors().col(k).transpose();
        z(k) = l > 0.0 ? vtb(k) / sl : 0.0;
      }
      // Prior weights: a small fraction of each parameter's data weight, with a floor (parameters
      // no torque depends on, e.g. link 1's mass, have data weight 0).
      const double mean_diag = ne.ata.diagonal().mean();
      Eigen::VectorXd wprior = Eigen::VectorXd::Zero(cols);
      for (Eigen::Index c = 0; c < 10 * n; ++c)
        wprior(c) = o.prior_weight * (ne.ata(c, c) + 1e-3 * mean_diag);
      // The unconstrained optimum of the same cost is linear: solve it directly and start Ceres
      // there (in log-Cholesky coordinates). When it is physically consistent, Ceres only confirms
      // it; otherwise Ceres moves to the best consistent parameters from the nearest consistent
      // point.
      if (pass == 0 && o.inertial) {
        Eigen::MatrixXd lhs = ne.ata;
        lhs.diagonal() += wprior;
        Eigen::VectorXd rhs = ne.atb + wprior.cwiseProduct(theta0);
        if (!link_friction) {
          const Eigen::VectorXd lin = lhs.ldlt().solve(rhs);
          for (int i = 0; i < n; ++i) {
            bool projected = false;
            const LinkParams pi = lin.segment<10>(10 * i);
            x[static_cast<std::size_t>(i)] = physical ? params_to_log_cholesky(pi, projected) : pi;
          }
        }
      }
      ceres::Problem::Options po;
      po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
      ceres::Problem problem(po);
      std::vector<double*> blocks;
      for (auto& xi : x) blocks.push_back(xi.data());
      for (auto& fj : f) blocks.push_back(fj.data());
      problem.AddResidualBlock(new CompressedCost(r, z, n, link_friction ? n : 0, physical),
                               nullptr, blocks);
      for (int i = 0; i < n; ++i) {
        LinkParams w;
        for (int k = 0; k < 10; ++k) w(k) = std::sqrt(wprior(10 * i + k));
        problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PriorCost, 10, 10>(
                                     new PriorCost(pi0.segment<10>(10 * i), w, physical)),
                                 nullptr, x[static_cast<std::size_t>(i)].data());
      }
      if (!o.inertial) {
        for (auto& xi : x) problem.SetParameterBlockConstant(xi.data());
      }
      for (int j = 0; j < static_cast<int>(f.size()); ++j) {
        double* fj = f[static_cast<std::size_t>(j)].data();
        if (!moves[static_cast<std::size_t>(j)]) {
          problem.SetParameterBlockConstant(fj);
          continue;
        }
        problem.SetParameterLowerBound(fj, 0, 0.0);  // Coulomb >= 0
        problem.SetParameterLowerBound(fj, 1, 0.0);  // viscous >= 0
      }
      ceres::Solve(solver_options(o), &problem, &cs);
      for (int i = 0; i < n; ++i) {
        if (physical) {
          log_cholesky_to_params(x[static_cast<std::size_t>(i)].data(), theta.data() + 10 * i);
        } else {
          theta.segment<10>(10 * i) = x[static_cast<std::size_t>(i)];
        }
      }
      for (int j = 0; j < static_cast<int>(f.size()); ++j) {
        for (int k = 0; k < 3; ++k)
          theta(10 * n + 3 * j + k) = f[static_cast<std::size_t>(j)][static_cast<std::size_t>(k)];
      }
      if (pass + 1 < passes) {
        const RowMatrix res = link_residuals(initial, p, link_friction, theta);
        weights.resize(res.rows(), res.cols());
        for (Eigen::Index k = 0; k < res.rows(); ++k) {
          for (int j = 0; j < n; ++j) weights(k, j) = loss_weight(loss.get(), res(k, j));
        }
      }
      // Standard deviations on the last pass: covariance of x, mapped to the standard
      // parameters, scaled by the residual variance with the filter's effective sample count
      // (after a low-pass at fc, samples 1 / (2 fc) apart are what is independent).
      if (pass + 1 == passes) {
        s.inertial_iterations = static_cast<int>(cs.iterations.size());
        s.inertial_termination = cs.BriefReport();
        if (cs.termination_type != ceres::CONVERGENCE) all_converged = false;
        const RowMatrix res = link_residuals(initial, p, link_friction, theta);
        s.tau_rms_initial = rms_cols(link_residuals(initial, p, link_friction, theta0));
        s.tau_rms_final = rms_cols(res);
        const double n_eff = std::max(
            1.0, static_cast<double>(res.size()) * std::min(1.0, 2.0 * o.filter.cutoff_hz * p.h));
        const double sigma2 = res.squaredNorm() / std::max(1.0, n_eff - static_cast<double>(rank));
        const double scale = sigma2 * n_eff / static_cast<double>(res.size());
        ceres::Covariance::Options co;
        co.algorithm_type = ceres::DENSE_SVD;
        co.null_space_rank = -1;
        co.min_reciprocal_condition_number = 1e-14;
        co.num_threads = 1;
        ceres::Covariance cov(co);
        std::vector<std::pair<const double*, const double*>> pairs;
        for (int i = 0; i < n; ++i)
          pairs.emplace_back(x[static_cast<std::size_t>(i)].data(),
                             x[static_cast<std::size_t>(i)].data());
        for (auto& fj : f) pairs.emplace_back(fj.data(), fj.data());
        const bool have_cov = cov.Compute(pairs, &problem);
        for (int i = 0; i < n; ++i) {
          const std::string link = initial.link_names()[static_cast<std::size_t>(i)];
          Eigen::Matrix<double, 10, 10, Eigen::RowMajor> cxx, jm;
          Eigen::Matrix<double, 10, 1> sd = Eigen::Matrix<double, 10, 1>::Constant(kNaN);
          if (have_cov &&
              cov.GetCovarianceBlock(x[static_cast<std::size_t>(i)].data(),
                                     x[static_cast<std::size_t>(i)].data(), cxx.data())) {
            double pp[10];
            if (physical) {
              map_with_jacobian(x[static_cast<std::size_t>(i)].data(), pp, jm.data());
            } else {
              jm.setIdentity();
            }
            sd = (scale * (jm * cxx * jm.transpose()).diagonal()).cwiseMax(0.0).cwiseSqrt();
          }
          if (o.inertial) {
            for (int k = 0; k < 10; ++k) {
              s.parameters.push_back({link + "." + link_param_names()[static_cast<std::size_t>(k)],
                                      pi0(10 * i + k), theta(10 * i + k), sd(k)});
            }
          }
        }
        for (int j = 0; j < static_cast<int>(f.size()); ++j) {
          double cjj[9];
          const bool ok =
              have_cov && cov.GetCovarianceBlock(f[static_cast<std::size_t>(j)].data(),
                                                 f[static_cast<std::size_t>(j)].data(), cjj);
          static constexpr const char* kNames[] = {"coulomb", "viscous", "offset"};
          for (int k = 0; k < 3; ++k) {
            s.parameters.push_back({joint_name(initial, j) + "." + kNames[k],
                                    theta0(10 * n + 3 * j + k), theta(10 * n + 3 * j + k),
                                    ok ? std::sqrt(std::max(0.0, scale * cjj[4 * k])) : kNaN});
          }
        }
      }
    }
    if (o.inertial) {
      s.inertial_done = true;
      if (s.base_rank < static_cast<int>(cols)) {
        s.warnings.push_back(std::to_string(cols - s.base_rank) + " of " + std::to_string(cols) +
                             " parameter directions are not identifiable from these logs (rank " +
                             std::to_string(s.base_rank) +
                             "); they keep their initial values through the prior");
      }
      // Parameters no sample depends on at all.
      Regressor reg(initial);
      const Normal ne = accumulate(initial, p, false, nullptr);
      const double dmax = ne.ata.diagonal().maxCoeff();
      std::string none;
      for (Eigen::Index c = 0; c < 10 * n; ++c) {
        if (ne.ata(c, c) <= 1e-20 * dmax) {
          none += (none.empty() ? "" : ", ") +
                  initial.link_names()[static_cast<std::size_t>(c / 10)] + "." +
                  link_param_names()[static_cast<std::size_t>(c % 10)];
        }
      }
      if (!none.empty())
        s.warnings.push_back("not identifiable (no torque depends on them): " + none);
      std::vector<model::LinkInertial> links;
      std::string inconsistent;
      for (int i = 0; i < n; ++i) {
        const LinkParams pi = theta.segment<10>(10 * i);
        const std::string name = initial.link_names()[static_cast<std::size_t>(i)];
        if (!physical && !(Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(pseudo_inertia(pi))
                               .eigenvalues()
                               .minCoeff() > 0.0)) {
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
        s.warnings.push_back(
            "base parameterization: the unconstrained solution is not physically consistent for " +
            inconsistent +
            "; its parameters are reported, the calibration keeps the initial "
            "inertias (use the physical parameterization to write identified links)");
      }
    }
    if (link_friction) {
      s.friction_done = true;
      for (int j = 0; j < n; ++j) {
        auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
        if (!moves[static_cast<std::size_t>(j)]) continue;
        jc.phi1 = jc.phi2 = jc.phi3 = jc.stribeck_torque = 0.0;
        jc.coulomb = theta(10 * n + 3 * j);
        jc.viscous = theta(10 * n + 3 * j + 1);
        jc.offset = theta(10 * n + 3 * j + 2);
      }
    }
  }

  // ---------------------------------------------------------------- motor side: B + friction
  if (o.friction && side == FrictionSide::motor) {
    s.friction_done = true;
    const model::RobotModel m0 = initial.with_calibration(initial.calibration());
    s.motor_rms_initial = rms_cols(motor_residuals(m0, p));
    const int nf = friction_size(o.friction_model);
    const std::vector<std::string> fnames = friction_names(o.friction_model);
    for (int j = 0; j < n; ++j) {
      auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
      if (!moves[static_cast<std::size_t>(j)]) continue;
      Eigen::VectorXd acc = p.ddtheta.col(j), vel = p.dtheta.col(j);
      Eigen::VectorXd rhs = p.tau_m.col(j) - p.tau.col(j);
      Eigen::VectorXd sw = Eigen::VectorXd::Ones(acc.size());
      double b = jc.motor_inertia;
      std::vector<double> fv = friction_start(o.friction_model, jc);
      const std::vector<double> f_init = friction_values(o.friction_model, jc);
      ceres::Solver::Summary cs;
      for (int pass = 0; pass < passes; ++pass) {
        ceres::Problem::Options po;
        ceres::Problem problem(po);
        problem.AddResidualBlock(new MotorCost(&acc, &vel, &rhs, &sw, o.friction_model), nullptr,
                                 &b, fv.data());
        problem.SetParameterLowerBound(&b, 0, 1e-6);
        if (o.friction_model == FrictionModel::sigmoid) {
          problem.SetParameterLowerBound(fv.data(), 0, 0.0);
          problem.SetParameterLowerBound(fv.data(), 1, 1e-3);
          problem.SetParameterUpperBound(fv.data(), 1, 1e3);
          problem.SetParameterLowerBound(fv.data(), 2, -1.0);
          problem.SetParameterUpperBound(fv.data(), 2, 1.0);
        } else {
          problem.SetParameterLowerBound(fv.data(), 0, 0.0);
          problem.SetParameterLowerBound(fv.data(), 1, 0.0);
          if (o.friction_model == FrictionModel::stribeck) {
            problem.SetParameterLowerBound(fv.data(), 3, 0.0);
            problem.SetParameterLowerBound(fv.data(), 4, 1e-3);
          }
        }
        ceres::Solve(solver_options(o), &problem, &cs);
        if (pass + 1 < passes) {
          std::vector<double> r(static_cast<std::size_t>(acc.size()));
          Eigen::VectorXd one = Eigen::VectorXd::Ones(acc.size());
          MotorCost c(&acc, &vel, &rhs, &one, o.friction_model);
          const double* xs[2] = {&b, fv.data()};
          c.Evaluate(xs, r.data(), nullptr);
          for (Eigen::Index k = 0; k < acc.size(); ++k)
            sw(k) = std::sqrt(loss_weight(loss.get(), r[static_cast<std::size_t>(k)]));
          continue;
        }
        if (cs.termination_type != ceres::CONVERGENCE) all_converged = false;
        const double n_eff = std::max(
            1.0, static_cast<double>(acc.size()) * std::min(1.0, 2.0 * o.filter.cutoff_hz * p.h));
        const double sigma2 = 2.0 * cs.final_cost / std::max(1.0, n_eff - 1.0 - nf);
        const double scale = sigma2 * n_eff / static_cast<double>(acc.size());
        ceres::Covariance::Options co;
        co.algorithm_type = ceres::DENSE_SVD;
        co.null_space_rank = -1;
        co.num_threads = 1;
        ceres::Covariance cov(co);
        std::vector<std::pair<const double*, const double*>> pairs = {{&b, &b},
                                                                      {fv.data(), fv.data()}};
        const bool have = cov.Compute(pairs, &problem);
        double cbb = kNaN;
        std::vector<double> cff(static_cast<std::size_t>(nf * nf), kNaN);
        if (have) {
          cov.GetCovarianceBlock(&b, &b, &cbb);
          cov.GetCovarianceBlock(fv.data(), fv.data(), cff.data());
        }
        s.parameters.push_back({jc.name + ".motor_inertia", jc.motor_inertia, b,
                                std::sqrt(std::max(0.0, scale * cbb))});
        for (int k = 0; k < nf; ++k) {
          s.parameters.push_back(
              {jc.name + "." + fnames[static_cast<std::size_t>(k)],
               f_init[static_cast<std::size_t>(k)], fv[static_cast<std::size_t>(k)],
               std::sqrt(std::max(0.0, scale * cff[static_cast<std::size_t>(k * nf + k)]))});
        }
      }
      jc.motor_inertia = b;
      set_friction(o.friction_model, fv.data(), jc);
    }
    const model::RobotModel m1 = initial.with_calibration(s.calibration);
    s.motor_rms_final = rms_cols(motor_residuals(m1, p));
  }

  // ---------------------------------------------------------------- elasticity
  if (o.elasticity) {
    s.elasticity_done = true;
    s.a_safe = true;
    for (int j = 0; j < n; ++j) {
      auto& jc = s.calibration.joints[static_cast<std::size_t>(j)];
      Eigen::VectorXd def = p.raw_theta.col(j) - p.raw_q.col(j);
      Eigen::VectorXd rate = p.raw_dtheta.col(j) - p.raw_dq.col(j);
      Eigen::VectorXd tau = p.raw_tau.col(j);
      double x[3] = {jc.stiffness / 1e3, jc.damping, 0.0};
      ceres::Problem problem;
      problem.AddResidualBlock(new JointCost(&def, &rate, &tau), nullptr, x);
      problem.SetParameterLowerBound(x, 0, 1e-6);
      problem.SetParameterLowerBound(x, 1, 0.0);
      ceres::Solver::Summary cs;
      ceres::Solve(solver_options(o), &problem, &cs);
      if (cs.termination_type != ceres::CONVERGENCE) all_converged = false;
      const double sigma2 =
          2.0 * cs.final_cost / std::max(1.0, static_cast<double>(def.size()) - 3.0);
      ceres::Covariance::Options co;
      co.algorithm_type = ceres::DENSE_SVD;
      co.null_space_rank = -1;
      co.num_threads = 1;
      ceres::Covariance cov(co);
      std::vector<std::pair<const double*, const double*>> pairs = {{x, x}};
      double c33[9] = {kNaN, 0, 0, 0, kNaN, 0, 0, 0, 0};
      if (cov.Compute(pairs, &problem)) cov.GetCovarianceBlock(x, x, c33);
      ElasticityResult e;
      e.joint = jc.name;
      e.stiffness = 1e3 * x[0];
      e.damping = x[1];
      e.stiffness_sd = 1e3 * std::sqrt(std::max(0.0, sigma2 * c33[0]));
      e.damping_sd = std::sqrt(std::max(0.0, sigma2 * c33[4]));
      // Damping needs the deflection rate to move: without taps the fit sees little of it.
      const double rate_rms =
          std::sqrt(rate.squaredNorm() / std::max<double>(1.0, static_cast<double>(rate.size())));
      if (!(e.damping_sd < 0.5 * std::max(e.damping, 1e-9)) ||
          rate_rms * e.damping <
              3.0 * p.noise_sd_max /
                  std::sqrt(std::max<double>(1.0, static_cast<double>(rate.size())))) {
        s.warnings.push_back("joint " + std::to_string(j + 1) + " '" + jc.name +
                             "': damping D is poorly identified (sd " + num(e.damping_sd) +
                             " Nm s/rad): the logs need taps that make the transmission ring");
      }
      s.parameters.push_back({jc.name + ".stiffness", jc.stiffness, e.stiffness, e.stiffness_sd});
      s.parameters.push_back({jc.name + ".damping", jc.damping, e.damping, e.damping_sd});
      jc.stiffness = e.stiffness;
      jc.damping = e.damping;
      const double zeta = e.damping / (2.0 * std::sqrt(e.stiffness * jc.motor_inertia));
      e.attenuation_model =
          zeta < 1.0 ? std::exp(-2.0 * std::numbers::pi * zeta / std::sqrt(1.0 - zeta * zeta))
                     : 0.0;
      // Measured: successive peak ratios in every tap window where this joint rings above
      // 10 x the sensor noise.
      std::vector<double> ratios;
      const double floor = 10.0 * std::max(p.noise_sd_max, 1e-3);
      for (const SampleMatrix& w : p.tap_windows) {
        const Eigen::VectorXd xj = w.col(j);
        if (xj.cwiseAbs().maxCoeff() < 2.0 * floor) continue;
        const std::vector<double> r = peak_ratios(xj, floor);
        ratios.insert(ratios.end(), r.begin(), r.end());
      }
      e.periods = static_cast<int>(ratios.size());
      if (ratios.empty()) {
        e.attenuation = kNaN;
      } else {
        std::sort(ratios.begin(), ratios.end());
        e.attenuation = ratios[ratios.size() / 2];
        if (!(s.recognizer_a > e.attenuation)) s.a_safe = false;
      }
      s.elasticity.push_back(e);
    }
    if (p.tap_windows.empty()) {
      s.warnings.push_back(
          "no single_tap labels in the logs: the ringing attenuation per period was not measured");
    }
  }

  s.calibration.source = "dteach identify from " + std::to_string(p.link_logs) +
                         " log(s) starting at: " + initial.calibration().source;
  try {
    s.calibration.validate();
  } catch (const ConfigError& e) {
    throw InputError(std::string("identify: the identified calibration is not valid: ") + e.what());
  }
  s.status =
      all_converged ? IdentifySummary::Status::converged : IdentifySummary::Status::no_convergence;
  s.message = all_converged
                  ? "every problem converged"
                  : "some problem stopped before convergence (iteration limit); see full_report()";
  return s;
}

EvaluationReport evaluate(const IdentifyOptions& o, const model::RobotModel& m,
                          std::span<const log::JointLog> logs) {
  o.validate();
  const detail::Prepared p = detail::prepare(o, m.dof(), noise_of(m), logs, false, false);
  EvaluationReport r;
  r.samples = p.q.rows();
  const bool link_friction = !p.has_motor;
  Eigen::VectorXd theta(link_columns(m.dof(), link_friction));
  theta.head(10 * m.dof()) = model_params(m);
  if (link_friction) theta.tail(3 * m.dof()) = link_friction_theta(m.calibration());
  r.tau_rms = rms_cols(link_residuals(m, p, link_friction, theta));
  if (p.has_motor) r.motor_rms = rms_cols(motor_residuals(m, p));
  // The momentum observer over each link log's contact-free rows (the observer restarts after
  // every excluded stretch, as it would after a contact).
  estimator::Options eo;
  eo.friction = link_friction;
  estimator::MomentumObserver obs(m, eo);
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(m.dof());
  long long count = 0;
  for (const log::JointLog& l : logs) {
    if (log::is_motor_log(l.meta)) continue;
    obs.reset();
    bool running = false;
    estimator::Input in{
        .q = JointVector(m.dof()), .dq = JointVector(m.dof()), .tau_J = JointVector(m.dof())};
    for (Eigen::Index k = 0; k < l.size(); ++k) {
      const double t = l.t()(k);
      bool free =
          l.q().row(k).allFinite() && l.dq().row(k).allFinite() && l.tau_J().row(k).allFinite();
      for (const log::Label& lb : l.labels) {
        if (t >= lb.t_start - o.label_margin_s && t <= lb.t_end + o.label_margin_s) free = false;
      }
      if (!free) {
        if (running) obs.reset();
        running = false;
        continue;
      }
      in.t = t;
      in.q = l.q().row(k).transpose();
      in.dq = l.dq().row(k).transpose();
      in.tau_J = l.tau_J().row(k).transpose();
      const JointVector& e = obs.step(in);
      if (running) {
        sum += e.cwiseAbs2();
        ++count;
      }
      running = true;
    }
  }
  r.tau_ext_rms = count > 0 ? Eigen::VectorXd((sum / static_cast<double>(count)).cwiseSqrt())
                            : Eigen::VectorXd::Zero(m.dof());
  return r;
}

namespace {
std::string vec(const Eigen::VectorXd& v) {
  std::ostringstream o;
  o.precision(4);
  for (Eigen::Index i = 0; i < v.size(); ++i) o << (i ? " " : "") << v(i);
  return o.str();
}
}  // namespace

std::string IdentifySummary::brief_report() const {
  std::ostringstream o;
  o.precision(4);
  o << "identify: " << (status == Status::converged ? "converged" : "NO CONVERGENCE") << ", "
    << samples << " contact-free samples at " << rate_hz << " Hz";
  if (inertial_done) {
    o << "; inertial: rank " << base_rank << "/" << inertial_params << ", cond " << condition_number
      << ", tau_J RMS "
      << tau_rms_initial.norm() / std::sqrt(std::max<Eigen::Index>(1, tau_rms_initial.size()))
      << " -> " << tau_rms_final.norm() / std::sqrt(std::max<Eigen::Index>(1, tau_rms_final.size()))
      << " Nm";
  }
  if (friction_done && motor_rms_final.size() > 0) {
    o << "; motor side RMS "
      << motor_rms_initial.norm() / std::sqrt(double(motor_rms_initial.size())) << " -> "
      << motor_rms_final.norm() / std::sqrt(double(motor_rms_final.size())) << " Nm";
  }
  if (elasticity_done) o << "; a = " << recognizer_a << (a_safe ? " is safe" : " is NOT safe");
  if (!warnings.empty()) o << "; " << warnings.size() << " warning(s)";
  return o.str();
}

std::string IdentifySummary::full_report() const {
  std::ostringstream o;
  o.precision(6);
  o << brief_report() << "\n" << message << "\n";
  for (const auto& w : warnings) o << "warning: " << w << "\n";
  if (inertial_done) {
    o << "inertial: " << inertial_termination << "\n";
    o << "  tau_J residual RMS per joint, initial [Nm]: " << vec(tau_rms_initial) << "\n";
    o << "  tau_J residual RMS per joint, final   [Nm]: " << vec(tau_rms_final) << "\n";
  }
  if (motor_rms_final.size() > 0) {
    o << "  motor residual RMS per joint, initial [Nm]: " << vec(motor_rms_initial) << "\n";
    o << "  motor residual RMS per joint, final   [Nm]: " << vec(motor_rms_final) << "\n";
  }
  for (const auto& e : elasticity) {
    o << "  " << e.joint << ": K = " << e.stiffness << " +- " << e.stiffness_sd
      << " Nm/rad, D = " << e.damping << " +- " << e.damping_sd
      << " Nm s/rad, ringing ratio per period measured " << e.attenuation << " (" << e.periods
      << " periods), locked-link model " << e.attenuation_model << "\n";
  }
  if (elasticity_done) {
    o << "  recognizer a = " << recognizer_a << (a_safe ? " exceeds" : " does NOT exceed")
      << " every measured ringing ratio\n";
  }
  o << "parameter, initial, identified, stddev\n";
  for (const auto& p : parameters)
    o << "  " << p.name << ", " << p.initial << ", " << p.value << ", " << p.stddev << "\n";
  return o.str();
}

}  // namespace dteach::identification
