#pragma once
// Private to the identification sources: the pieces the Ceres problems of Identify() are built
// from (parameterizations, cost functions, friction models, the link-side regression and its
// residuals), shared by the solve (identify.cpp) and the held-out evaluation.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "dteach/core/number.hpp"
#include "dteach/identification/identify.hpp"
#include "dteach/identification/regressor.hpp"
#include "identify_data.hpp"

namespace dteach::identification::detail {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

inline std::string num(double v) { return format_shortest(v); }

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

Eigen::Matrix4d pseudo_inertia(const LinkParams& p);
// Inverse map; `projected` is set when J had to be lifted to positive definite first.
Eigen::Matrix<double, 10, 1> params_to_log_cholesky(const LinkParams& p, bool& projected);
// p(x) and dp/dx (10 x 10) by forward-mode automatic differentiation.
void map_with_jacobian(const double* x, double* p, double* jac_row_major);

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
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override;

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
int friction_size(FrictionModel m);
std::vector<std::string> friction_names(FrictionModel m);
std::vector<double> friction_values(FrictionModel m, const model::JointCalibration& j);
void set_friction(FrictionModel m, const double* f, model::JointCalibration& j);
// A friction start that the chosen model can move from: a sigmoid calibration fitted with a
// Coulomb model starts at its high-speed torque, and the other way round.
std::vector<double> friction_start(FrictionModel m, const model::JointCalibration& j);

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
  bool Evaluate(double const* const* x, double* res, double** jac) const override;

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
  bool Evaluate(double const* const* x, double* res, double** jac) const override;

 private:
  const Eigen::VectorXd *def_, *rate_, *tau_;
};

// ------------------------------------------------------------------ solver settings
std::unique_ptr<ceres::LossFunction> make_loss(const IdentifyOptions& o);
// IRLS weight of a residual r under the loss: rho'(r^2) (1 without a loss).
double loss_weight(const ceres::LossFunction* loss, double r);
ceres::Solver::Options solver_options(const IdentifyOptions& o);

// ------------------------------------------------------------------ link-side friction
// The link-side friction inside the tau_J regression (docs/identification.md, "Friction on the
// link side"). Per joint, the friction model's linear coefficients are regression columns and its
// shape parameters (the sigmoid's phi2, phi3; Stribeck's velocity) are held at `shape` during the
// linear solve; identify_inertial.cpp refits the shape in turn. The coefficients are the link
// side's, i.e. the link share times the curve's.
struct LinkFriction {
  FrictionModel model = FrictionModel::sigmoid;
  // Per joint: sigmoid (phi2 [s/rad], phi3 [rad/s]); stribeck (stribeck_velocity [rad/s], unused).
  std::vector<std::array<double, 2>> shape;

  // sigmoid: phi1 (the offset held); coulomb: coulomb, viscous, offset; stribeck: + stribeck_torque.
  [[nodiscard]] int per_joint() const noexcept;
  // The column of the offset, -1 when the offset is held (sigmoid).
  [[nodiscard]] int offset_index() const noexcept { return model == FrictionModel::sigmoid ? -1 : 2; }
  [[nodiscard]] bool shaped() const noexcept { return model != FrictionModel::coulomb_viscous; }
  [[nodiscard]] std::vector<std::string> names() const;
  // The basis functions of joint j at the link velocity v [rad/s]: out[0 .. per_joint()).
  void basis(int j, double v, double* out) const noexcept;
  // A calibration joint's start in this form: its shape into shape[j], its coefficients returned
  // (not yet times the link share).
  std::vector<double> start(int j, const model::JointCalibration& jc);
  // Writes coefficients `c` (the curve's, i.e. divided by the share) and shape j into jc.
  void write(int j, const double* c, model::JointCalibration& jc) const;
};

// ------------------------------------------------------------------ link-side regression
std::string joint_name(const model::RobotModel& m, int j);

// Accumulates A^T W A and A^T W tau of the link-side regression over the prepared samples;
// `weights` (samples x dof) empty = 1.
struct Normal {
  Eigen::MatrixXd ata;
  Eigen::VectorXd atb;
  double btb = 0.0;
};

// `lf` null: no link friction columns. After the 10 x dof inertial columns, lf->per_joint()
// columns per joint.
Eigen::Index link_columns(int dof, const LinkFriction* lf);
void regressor_rows(Regressor& reg, const Prepared& p, Eigen::Index k, const LinkFriction* lf,
                    RowMatrix& y);
Normal accumulate(const model::RobotModel& m, const Prepared& p, const LinkFriction* lf,
                  const RowMatrix* weights);
// Per-joint residual tau - Y theta of the prepared samples (and the loss weights of them).
RowMatrix link_residuals(const model::RobotModel& m, const Prepared& p, const LinkFriction* lf,
                         const Eigen::VectorXd& theta);
Eigen::VectorXd rms_cols(const RowMatrix& r);
RowMatrix motor_residuals(const model::RobotModel& m, const Prepared& p);
FrictionSide resolve_side(const IdentifyOptions& o, bool has_motor, const model::Calibration& c);
std::vector<double> noise_of(const model::RobotModel& m);

// Ratios of successive same-sign peaks of a ringing signal, starting at its largest peak, while
// the peaks stay above `floor`.
std::vector<double> peak_ratios(const Eigen::VectorXd& x, double floor);

}  // namespace dteach::identification::detail
