// The pieces of the identification problems (identify_problem.hpp): log-Cholesky inertia,
// cost functions, friction models, solver settings, the link-side regression and its residuals.
#include "identify_problem.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <vector>

#include "dteach/core/worker_pool.hpp"

namespace dteach::identification::detail {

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

bool CompressedCost::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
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

bool MotorCost::Evaluate(double const* const* x, double* res, double** jac) const {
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
      // s^2 e = ds/dx; a trial phi2 far out overflows e (s = 0 there, and so is the slope).
      const double g1 = std::isfinite(e1) ? s1 * s1 * e1 : 0.0;
      const double g0 = std::isfinite(e0) ? s0 * s0 * e0 : 0.0;
      d[0] = s1 - s0;
      d[1] = f[0] * (g1 * (v + f[2]) - g0 * f[2]);
      d[2] = f[0] * f[1] * (g1 - g0);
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

bool JointCost::Evaluate(double const* const* x, double* res, double** jac) const {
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

int LinkFriction::per_joint() const noexcept {
  switch (model) {
    case FrictionModel::sigmoid:
      return 1;
    case FrictionModel::coulomb_viscous:
      return 3;
    case FrictionModel::stribeck:
      return 4;
  }
  return 3;
}

std::vector<std::string> LinkFriction::names() const {
  switch (model) {
    case FrictionModel::sigmoid:
      return {"phi1"};
    case FrictionModel::coulomb_viscous:
      return {"coulomb", "viscous", "offset"};
    case FrictionModel::stribeck:
      return {"coulomb", "viscous", "offset", "stribeck_torque"};
  }
  return {};
}

void LinkFriction::basis(int j, double v, double* out) const noexcept {
  const std::array<double, 2>& sh = shape[static_cast<std::size_t>(j)];
  if (model == FrictionModel::sigmoid) {
    // model::friction's sigmoid with phi1 = 1 (0 at v = 0; its offset is held, as on the motor
    // side: a free one would trade off against phi3).
    out[0] = 1.0 / (1.0 + std::exp(-sh[0] * (v + sh[1]))) - 1.0 / (1.0 + std::exp(-sh[0] * sh[1]));
    return;
  }
  const double sg = v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
  out[0] = sg;
  out[1] = v;
  out[2] = 1.0;
  if (model == FrictionModel::stribeck) {
    const double r = v / sh[0];
    out[3] = std::exp(-r * r) * sg;
  }
}

std::vector<double> LinkFriction::start(int j, const model::JointCalibration& jc) {
  const std::vector<double> f = friction_start(model, jc);
  std::array<double, 2>& sh = shape[static_cast<std::size_t>(j)];
  switch (model) {
    case FrictionModel::sigmoid:
      sh = {f[1], f[2]};
      return {f[0]};
    case FrictionModel::coulomb_viscous:
      sh = {0.0, 0.0};
      return f;
    case FrictionModel::stribeck:
      sh = {f[4], 0.0};
      return {f[0], f[1], f[2], f[3]};
  }
  return f;
}

void LinkFriction::write(int j, const double* c, model::JointCalibration& jc) const {
  const std::array<double, 2>& sh = shape[static_cast<std::size_t>(j)];
  switch (model) {
    case FrictionModel::sigmoid: {
      const double f[3] = {c[0], sh[0], sh[1]};
      set_friction(model, f, jc);  // the offset kept
      return;
    }
    case FrictionModel::coulomb_viscous:
      set_friction(model, c, jc);
      return;
    case FrictionModel::stribeck: {
      const double f[5] = {c[0], c[1], c[2], c[3], sh[0]};
      set_friction(model, f, jc);
      return;
    }
  }
}

Eigen::Index link_columns(int dof, const LinkFriction* lf) {
  return 10 * dof + (lf ? lf->per_joint() * dof : 0);
}

void regressor_rows(Regressor& reg, const Prepared& p, Eigen::Index k, const LinkFriction* lf,
                    RowMatrix& y) {
  const int n = p.dof;
  reg.compute(p.q.row(k).data(), p.dq.row(k).data(), p.ddq.row(k).data(), y.leftCols(10 * n));
  if (lf) {
    const int w = lf->per_joint();
    y.rightCols(w * n).setZero();
    double b[4];
    for (int j = 0; j < n; ++j) {
      lf->basis(j, p.dq(k, j), b);
      for (int c = 0; c < w; ++c) y(j, 10 * n + w * j + c) = b[c];
    }
  }
}

Normal accumulate(const model::RobotModel& m, const Prepared& p, const LinkFriction* lf,
                  const RowMatrix* weights) {
  const int n = p.dof;
  const Eigen::Index cols = link_columns(n, lf);
  Normal ne;
  ne.ata = Eigen::MatrixXd::Zero(cols, cols);
  ne.atb = Eigen::VectorXd::Zero(cols);
  // The samples are cut into blocks of kBlock, whatever the thread count; the threads fill a
  // block's rows (the regressor, 2/3 of the time), and the blocks are added to A^T A one after
  // another in block order, one rank update each. So the sums are the same bits for any thread
  // count.
  constexpr Eigen::Index kBlock = 64;  // samples per rank update
  constexpr Eigen::Index kBatch = 32;  // blocks filled while the previous batch is added
  const Eigen::Index samples = p.q.rows();
  const Eigen::Index blocks = (samples + kBlock - 1) / kBlock;
  struct Block {
    RowMatrix a;
    Eigen::VectorXd b;
    Eigen::Index rows = 0;
  };
  /// Rows of block `blk` (samples kBlock * blk on), weighted, into `out`.
  auto fill = [&](Regressor& reg, RowMatrix& y, Eigen::Index blk, Block& out) {
    out.a.resize(kBlock * n, cols);
    out.b.resize(kBlock * n);
    out.rows = 0;
    const Eigen::Index end = std::min(samples, (blk + 1) * kBlock);
    for (Eigen::Index k = blk * kBlock; k < end; ++k) {
      regressor_rows(reg, p, k, lf, y);
      for (int j = 0; j < n; ++j) {
        const double s = weights ? std::sqrt((*weights)(k, j)) : 1.0;
        out.a.row(out.rows) = s * y.row(j);
        out.b(out.rows) = s * p.tau(k, j);
        ++out.rows;
      }
    }
  };
  auto add = [&](const Block& blk) {
    if (blk.rows == 0) return;
    const auto a = blk.a.topRows(blk.rows);
    const auto b = blk.b.head(blk.rows);
    ne.ata.selfadjointView<Eigen::Lower>().rankUpdate(a.transpose());
    ne.atb.noalias() += a.transpose() * b;
    ne.btb += b.squaredNorm();
  };
  const int threads = static_cast<int>(std::clamp<Eigen::Index>(p.threads, 1, std::max<Eigen::Index>(blocks, 1)));
  if (threads <= 1) {
    Regressor reg(m);
    RowMatrix y(n, cols);
    Block one;
    for (Eigen::Index blk = 0; blk < blocks; ++blk) {
      fill(reg, y, blk, one);
      add(one);
    }
  } else {
    // Two batches of blocks: one being filled while the other is added. The pool's loop over
    // `threads` lanes is one batch; lane w fills blocks with scratch w (a lane runs on one thread
    // at a time), lane 0 first adds the previous batch in block order. Whichever thread runs a
    // lane, every block's rows and the order of the adds are the same.
    WorkerPool pool(threads, WorkerPool::Wait::joined_workers);
    std::array<std::vector<Block>, 2> batch;
    for (auto& v : batch) v.resize(static_cast<std::size_t>(std::min(kBatch, blocks)));
    std::vector<Regressor> regs(static_cast<std::size_t>(threads), Regressor(m));
    std::vector<RowMatrix> ys(static_cast<std::size_t>(threads), RowMatrix(n, cols));
    const Eigen::Index batches = (blocks + kBatch - 1) / kBatch;
    for (Eigen::Index i = 0; i <= batches; ++i) {
      std::atomic<Eigen::Index> next{0};
      const Eigen::Index first = i * kBatch;
      const Eigen::Index count = i < batches ? std::min(kBatch, blocks - first) : 0;
      auto& filling = batch[static_cast<std::size_t>(i % 2)];
      pool.run(static_cast<std::size_t>(threads), [&](std::size_t w) {
        if (w == 0 && i > 0) {
          const auto& ready = batch[static_cast<std::size_t>((i - 1) % 2)];
          const Eigen::Index done = std::min(kBatch, blocks - (i - 1) * kBatch);
          for (Eigen::Index b = 0; b < done; ++b) add(ready[static_cast<std::size_t>(b)]);
        }
        for (Eigen::Index b = next.fetch_add(1); b < count; b = next.fetch_add(1))
          fill(regs[w], ys[w], first + b, filling[static_cast<std::size_t>(b)]);
      });
    }
  }
  ne.ata = ne.ata.selfadjointView<Eigen::Lower>();
  return ne;
}

RowMatrix link_residuals(const model::RobotModel& m, const Prepared& p, const LinkFriction* lf,
                         const Eigen::VectorXd& theta) {
  const int n = p.dof;
  const Eigen::Index samples = p.q.rows();
  RowMatrix r(samples, n);
  // Each row on its own: contiguous ranges of rows per thread, the same bits for any count.
  const int threads = static_cast<int>(std::clamp<Eigen::Index>(p.threads, 1, std::max<Eigen::Index>(samples / 256, 1)));
  // Built here, on one thread, and copied per lane: building reads the shared model's chain,
  // whose KDL joints cache their last pose in mutable members (docs/model.md).
  const Regressor proto(m);
  WorkerPool pool(threads);  // one loop of `threads` ranges: its threads start once either way
  pool.run(static_cast<std::size_t>(threads), [&](std::size_t w) {
    Regressor reg = proto;
    RowMatrix y(n, link_columns(n, lf));
    const auto lane = static_cast<Eigen::Index>(w);
    const Eigen::Index from = samples * lane / threads, to = samples * (lane + 1) / threads;
    for (Eigen::Index k = from; k < to; ++k) {
      regressor_rows(reg, p, k, lf, y);
      r.row(k) = (p.tau.row(k).transpose() - y * theta).transpose();
    }
  });
  return r;
}

Eigen::VectorXd rms_cols(const RowMatrix& r) {
  if (r.rows() == 0) return Eigen::VectorXd::Zero(r.cols());
  return (r.colwise().squaredNorm() / static_cast<double>(r.rows())).cwiseSqrt().transpose();
}

RowMatrix motor_residuals(const model::RobotModel& m, const Prepared& p) {
  RowMatrix r(p.q.rows(), p.dof);
  for (int j = 0; j < p.dof; ++j) {
    const auto& jc = m.calibration().joints[static_cast<std::size_t>(j)];
    for (Eigen::Index k = 0; k < p.q.rows(); ++k) {
      r(k, j) = p.tau_m(k, j) - p.tau(k, j) - jc.motor_inertia * p.ddtheta(k, j) -
                model::motor_friction(jc, p.dtheta(k, j));
    }
  }
  return r;
}

FrictionSide resolve_side(const IdentifyOptions& o, bool has_motor, const model::Calibration& c) {
  if (o.friction_side != FrictionSide::automatic) return o.friction_side;
  // Motor side only when the motor logs exist and the calibration puts friction there.
  bool motor_share = false;
  for (const auto& j : c.joints) motor_share = motor_share || j.friction_link_share < 1.0;
  return has_motor && motor_share ? FrictionSide::motor : FrictionSide::link;
}

std::vector<double> noise_of(const model::RobotModel& m) {
  std::vector<double> s;
  for (const auto& j : m.calibration().joints) s.push_back(j.torque_noise);
  return s;
}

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

}  // namespace dteach::identification::detail
