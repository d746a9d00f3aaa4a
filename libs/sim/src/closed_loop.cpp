// Closed-loop simulation: arm + cascade controller + momentum observer + recorder.
#include "dteach/sim/closed_loop.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <kdl/chain.hpp>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::sim {

namespace {

/// Largest number of log rows start_log() preallocates (a typo must not eat the machine).
constexpr double kMaxLogRows = 5e7;

}  // namespace

namespace detail {
const std::string& panda_sim_yaml();
}  // namespace detail

const std::string& panda_sim_calibration_yaml() { return detail::panda_sim_yaml(); }

const controller::Params& panda_sim_controller_params() {
  static const controller::Params p =
      controller::parse_params(detail::panda_sim_yaml(), "calibration/panda-sim.yaml (built in)");
  return p;
}

namespace {

bool same_frame(const KDL::Frame& a, const KDL::Frame& b) {
  for (int i = 0; i < 3; ++i) {
    if (a.p(i) != b.p(i)) return false;
    for (int j = 0; j < 3; ++j) {
      if (a.M(i, j) != b.M(i, j)) return false;
    }
  }
  return true;
}

/// Exactly the embedded Panda: the same joints and frames, link inertias and calibration.
bool is_embedded_panda(const model::RobotModel& m) {
  static const model::RobotModel panda = model::RobotModel::panda();  // thread-safe init
  static const std::string panda_yaml = model::to_yaml(panda.calibration());
  // The embedded chain's joint names and segment frames, read once in the (thread-safe) static
  // initialisation: KDL's Segment::pose() caches its last pose in mutable members, so dataset
  // workers calling it on this one shared chain would race (docs/model.md).
  struct Segments {
    std::vector<std::string> joints;
    std::vector<KDL::Frame> at0;
    std::vector<KDL::Frame> at1;
  };
  static const Segments panda_segments = [] {
    Segments out;
    const KDL::Chain& b = panda.chain();
    for (unsigned int s = 0; s < b.getNrOfSegments(); ++s) {
      const KDL::Segment& y = b.getSegment(s);
      out.joints.push_back(y.getJoint().getName());
      out.at0.push_back(y.pose(0.0));
      out.at1.push_back(y.pose(1.0));
    }
    return out;
  }();
  if (m.dof() != panda.dof() || m.link_names() != panda.link_names()) return false;
  // `m` is the caller's own model (each dataset worker simulates with its own clone).
  const KDL::Chain& a = m.chain();
  if (a.getNrOfSegments() != panda_segments.joints.size()) return false;
  for (unsigned int s = 0; s < a.getNrOfSegments(); ++s) {
    const KDL::Segment& x = a.getSegment(s);
    if (x.getJoint().getName() != panda_segments.joints[s] ||
        !same_frame(x.pose(0.0), panda_segments.at0[s]) ||
        !same_frame(x.pose(1.0), panda_segments.at1[s])) {
      return false;
    }
  }
  for (int i = 0; i < m.dof(); ++i) {
    const model::LinkInertial p = m.link_inertial(i);
    const model::LinkInertial q = panda.link_inertial(i);
    if (p.mass != q.mass || p.com != q.com || p.inertia != q.inertia) return false;
  }
  return model::to_yaml(m.calibration()) == panda_yaml;
}

}  // namespace

std::string model_provenance(const model::RobotModel& model) {
  if (is_embedded_panda(model)) return {};
  const model::Calibration& c = model.calibration();
  if (c.source.empty()) return "calibration of robot '" + c.robot + "' without a source";
  // One line, so that the log can go to CSV (whose metadata lines cannot hold a line break).
  std::string one_line = c.source;
  std::replace_if(one_line.begin(), one_line.end(), [](char ch) { return ch == '\n' || ch == '\r'; },
                  ' ');
  return one_line;
}

log::BehaviorState behavior_state(controller::Mode mode) noexcept {
  switch (mode) {
    case controller::Mode::position:
      return log::BehaviorState::locked;
    case controller::Mode::compliant:
      return log::BehaviorState::compliant;
    case controller::Mode::force_free:
      return log::BehaviorState::force_free;
    case controller::Mode::emergency_stop:
      return log::BehaviorState::emergency_stop;
  }
  return log::BehaviorState::locked;
}

long long ClosedLoopOptions::log_decimation() const noexcept {
  const double ratio = 1.0 / (control_period() * log_rate_hz);
  if (!std::isfinite(ratio) || ratio < 0.5 || ratio > 1e9) return 0;
  return std::llround(ratio);
}

void ClosedLoopOptions::validate(int dof) const {
  arm.validate();
  const Validator v("closed-loop option");
  if (substeps < 1 || substeps > 100)
    v.fail("substeps", std::to_string(substeps), "must be in 1..100");
  v.positive("log_rate_hz", log_rate_hz);
  const double ratio = 1.0 / (control_period() * log_rate_hz);
  const long long d = log_decimation();
  if (d < 1 || std::abs(ratio - static_cast<double>(d)) > 1e-6 * ratio) {
    v.fail("log_rate_hz", log_rate_hz,
           "must divide the control rate " + format_shortest(1.0 / control_period()) +
               " Hz (1 / (arm.dt * substeps)) into an integer number of periods");
  }
  controller.validate(dof);
  observer.validate(dof);
  if (realism) {
    if (!realism->plant || realism->plant->dof() != dof)
      v.fail("realism", "its plant must have the loop's " + std::to_string(dof) + " joints");
    if (observer.inertia_scale != 1.0) {
      v.fail("observer.inertia_scale", observer.inertia_scale,
             "must be 1 with realism (the plant already differs from the observer's model)");
    }
  }
}

ClosedLoop::ClosedLoop(const model::RobotModel& model, ClosedLoopOptions options)
    : model_(&model),
      options_((options.validate(model.dof()), std::move(options))),
      arm_(options_.realism ? *options_.realism->plant : model, options_.arm),
      ctrl_(options_.controller, model.dof()),
      observer_(model, options_.observer) {
  const auto n = static_cast<Eigen::Index>(model.dof());
  for (auto* v : {&in_.q, &in_.dq, &in_.theta, &in_.dtheta, &in_.tau_J, &in_.g, &in_.tau_f,
                  &in_.q_set, &in_.dq_set, &out_.tau_m, &out_.tau_J_des, &tau_ext_, &tau_true_,
                  &g_prev_, &g_mean_, &b_acc_}) {
    v->setZero(n);
  }
  m_acc_.setZero(n, n);
  if (options_.realism) {
    real_ = std::make_unique<RealisticSensing>(model, options_.realism, options_.control_period());
  }
  decimation_ = options_.log_decimation();
  reset(JointVector::Zero(n));
}

ClosedLoop::ClosedLoop(ClosedLoop&&) noexcept = default;
ClosedLoop::~ClosedLoop() = default;

void ClosedLoop::reset(const JointVector& q0) {
  arm_.reset(q0);
  ctrl_.reset(q0);
  observer_.reset();
  if (real_) real_->reset();
  in_.q_set = q0;
  in_.dq_set.setZero();
  in_.mode = controller::Mode::position;
  out_.mode = controller::Mode::position;
  out_.tau_m = arm_.motor_torque();
  out_.tau_J_des = arm_.motor_torque();
  tau_ext_.setZero();
  periods_ = 0;
  mode_pending_ = false;
  recorded_state_.reset();
  recording_ = false;
  rows_ = 0;
  dropped_ = 0;
}

void ClosedLoop::set_mode(controller::Mode mode) noexcept {
  mode_pending_ = true;
  pending_mode_ = mode;
}

void ClosedLoop::set_setpoint(const JointVector& q_set, const JointVector& dq_set) noexcept {
  if (q_set.size() != in_.q_set.size() || dq_set.size() != in_.dq_set.size()) return;
  in_.q_set = q_set;
  in_.dq_set = dq_set;
}

void ClosedLoop::start_log(double duration_s) {
  const Validator v("closed-loop option");
  if (!Validator::within(duration_s, at_least(0.0), unbounded()))
    v.fail("log duration", duration_s, "must be a finite number >= 0 [s]");
  const double rows = std::floor(duration_s * options_.log_rate_hz + 1e-9) + 1.0;
  if (rows > kMaxLogRows) v.fail("log duration", duration_s, "gives more than 5e7 log rows");
  log_ = log::JointLog{};
  log_.layout.dof = arm_.dof();
  log_.layout.set_channel(log::Channel::tau_J, true);
  log_.layout.set_channel(log::Channel::tau_ext, true);
  log_.layout.set_channel(log::Channel::tau_ext_true, true);
  log_.layout.has_state = true;
  log_.samples.resize(log_.layout, static_cast<log::Index>(rows));
  rows_ = 0;
  dropped_ = 0;
  first_period_ = periods_;
  recording_ = true;
}

log::JointLog ClosedLoop::finish_log(log::Metadata meta, std::vector<log::Label> labels) {
  recording_ = false;
  log::JointLog out = std::move(log_);
  log_ = log::JointLog{};
  // Shrink to the recorded rows.
  log::SampleBlock& s = out.samples;
  const log::Index n = rows_;
  s.t.conservativeResize(n);
  s.state.conservativeResize(n);
  for (log::Channel c : log::kAllChannels) {
    if (out.layout.has_channel(c)) s[c].conservativeResize(n, out.layout.dof);
  }
  meta.dof = out.layout.dof;
  if (std::string p = model_provenance(*model_); !p.empty()) {
    meta.extra[std::string(kModelMetaKey)] = std::move(p);
  }
  out.meta = std::move(meta);
  out.labels = std::move(labels);
  if (n > 0) {
    log::validate_labels(out.labels, s.t[0], s.t[n - 1], out.layout.dof,
                         Where{.file = "", .log = out.meta.name, .row = -1, .column = "labels"});
  }
  rows_ = 0;
  return out;
}

void ClosedLoop::step() noexcept {
  const double t = arm_.time();
  // 1. Sense (the encoders' q and dq: what a real controller and log see).
  in_.t = t;
  in_.q = arm_.q_measured();
  in_.dq = arm_.dq_measured();
  in_.theta = arm_.theta();
  in_.dtheta = arm_.dtheta();
  in_.tau_J = arm_.tau_J_measured();
  arm_.gravity_at(in_.q, in_.g);
  const auto& joints = model_->calibration().joints;
  if (options_.friction_compensation) {
    // The controller adds tau_f to the motor command after its torque loop. The motor-side share
    // acts there directly; the link-side share must reach the sensor's set point, which the loop
    // tau_m = tau_d + k (tau_d - tau_J) does when tau_d is raised by it: (1 + k) times it on tau_m.
    const JointVector& k_torque = ctrl_.params().k_torque;
    for (Eigen::Index i = 0; i < in_.tau_f.size(); ++i) {
      const model::JointCalibration& jc = joints[static_cast<std::size_t>(i)];
      in_.tau_f[i] = model::motor_friction(jc, in_.dtheta[i]) +
                     (1.0 + k_torque[i]) * model::link_friction(jc, in_.dq[i]);
    }
  } else {
    in_.tau_f.setZero();
  }
  if (mode_pending_) {
    mode_pending_ = false;
    if (pending_mode_ == controller::Mode::position && in_.mode != controller::Mode::position) {
      in_.q_set = in_.q;  // locked where it is
      in_.dq_set.setZero();
    }
    in_.mode = pending_mode_;
  }
  // 2. Control.
  ctrl_.step(in_, out_);
  // 3. Estimate. The momentum observer reuses the model terms the arm evaluated over the last
  //    period (its steps' midpoints), so it costs no dynamics evaluation of its own.
  // With realism the estimator reads the offset torque and the nominal model's terms.
  const JointVector& tau_read = real_ ? real_->sensed_tau_J(t, in_.tau_J) : in_.tau_J;
  if (options_.observer.method == estimator::Method::static_model) {
    tau_ext_ = (real_ ? real_->gravity(in_.q) : in_.g) - tau_read;
    if (options_.observer.friction) {
      for (Eigen::Index i = 0; i < tau_ext_.size(); ++i)
        tau_ext_[i] += model::link_friction(joints[static_cast<std::size_t>(i)], in_.dq[i]);
    }
  } else {
    g_mean_ = 0.5 * (in_.g + g_prev_);
    if (real_) {
      real_->observer_terms(in_.q, in_.dq);
      tau_ext_ = observer_.step(t, in_.dq, tau_read, real_->mass_mid(), real_->bias_mid(), g_mean_);
    } else if (options_.substeps == 1) {
      tau_ext_ = observer_.step(t, in_.dq, in_.tau_J, arm_.mass_matrix_mid(), arm_.bias_mid(), g_mean_);
    } else {
      tau_ext_ = observer_.step(t, in_.dq, in_.tau_J, m_acc_, b_acc_, g_mean_);
    }
  }
  if (real_) tau_ext_ = real_->filter(tau_ext_);
  g_prev_ = in_.g;
  // 4. Record.
  if (recording_ && (periods_ - first_period_) % decimation_ == 0) {
    if (rows_ < log_.samples.rows()) {
      log::SampleBlock& s = log_.samples;
      s.t[rows_] = t;
      s[log::Channel::q].row(rows_) = in_.q.transpose();
      s[log::Channel::dq].row(rows_) = in_.dq.transpose();
      s[log::Channel::tau_J].row(rows_) = tau_read.transpose();
      s[log::Channel::tau_ext].row(rows_) = tau_ext_.transpose();
      arm_.contact_torque(t, tau_true_);
      s[log::Channel::tau_ext_true].row(rows_) = tau_true_.transpose();
      s.state[rows_] = static_cast<int>(recorded_state_.value_or(behavior_state(out_.mode)));
      ++rows_;
    } else {
      ++dropped_;
    }
  }
  // 5. Integrate.
  arm_.set_motor_torque(out_.tau_m);
  if (options_.substeps == 1) {
    arm_.step();
  } else {
    // Means of the steps' midpoint terms over the period, for the next observer step.
    m_acc_.setZero();
    b_acc_.setZero();
    const double w = 1.0 / options_.substeps;
    for (int i = 0; i < options_.substeps; ++i) {
      arm_.step();
      m_acc_ += w * arm_.mass_matrix_mid();
      b_acc_ += w * arm_.bias_mid();
    }
  }
  ++periods_;
}

}  // namespace dteach::sim
