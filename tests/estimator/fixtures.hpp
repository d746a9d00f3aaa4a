#pragma once
// Shared fixtures of the estimator tests: the Panda, a pose, and a synthetic motion under a
// contact-torque step whose joint torques come from KDL's inverse dynamics (model::Workspace, the
// test reference), so nothing here is computed by the code under test.
#include <initializer_list>
#include <vector>

#include "dteach/estimator/estimator.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"

namespace dteach::estimator::testing {

inline const model::RobotModel& panda() {
  static const model::RobotModel m = model::RobotModel::panda();
  return m;
}

inline JointVector vec(std::initializer_list<double> v) {
  JointVector out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

// A pose away from singularities and joint limits.
inline const JointVector kPose = vec({0.3, -0.5, 0.2, -2.0, 0.4, 1.6, 0.7});

inline JointVector friction_at(const JointVector& dq) {
  JointVector f(dq.size());
  for (Eigen::Index i = 0; i < dq.size(); ++i) {
    f[i] = model::friction(panda().calibration().joints[static_cast<size_t>(i)], dq[i]);
  }
  return f;
}

// Synthetic motion q(t) = q0 + A sin(w t + phase), joint i with its own frequency, fast enough
// that Coriolis terms are several Nm; tau_J = M ddq + C dq + g + tau_f - tau_c(t), i.e. the arm
// moving exactly so under the contact torque tau_c, which steps from 0 to kContact at kStepTime.
struct Trajectory {
  const JointVector amp = vec({0.4, 0.3, 0.4, 0.4, 0.5, 0.5, 0.6});    // [rad]
  const JointVector w = vec({3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0});      // [rad/s]
  const JointVector phase = vec({0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0});  // [rad]
  void at(double t, JointVector& q, JointVector& dq, JointVector& ddq) const {
    q.resize(7);
    dq.resize(7);
    ddq.resize(7);
    for (int i = 0; i < 7; ++i) {
      const double s = std::sin(w[i] * t + phase[i]);
      const double c = std::cos(w[i] * t + phase[i]);
      q[i] = kPose[i] + amp[i] * s;
      dq[i] = amp[i] * w[i] * c;
      ddq[i] = -amp[i] * w[i] * w[i] * s;
    }
  }
};

inline const JointVector kContact = vec({5.0, -4.0, 3.0, -2.0, 1.0, -1.0, 0.5});  // [Nm]
inline constexpr double kStepTime = 0.5;  // [s]

// An observer input with the contact torque that produced it.
struct Sample : Input {
  JointVector contact;
};

inline Sample make_sample(model::Workspace& ws, const Trajectory& traj, double t) {
  Sample s;
  s.t = t;
  JointVector ddq;
  traj.at(t, s.q, s.dq, ddq);
  ws.inverse_dynamics(s.q, s.dq, ddq, s.tau_J);
  s.contact = t >= kStepTime ? kContact : JointVector::Zero(7);
  s.tau_J += friction_at(s.dq) - s.contact;
  return s;
}

// A link log of that motion sampled every dt from t = 0 (q, dq, tau_J).
inline log::JointLog synthetic_log(int rows, double dt) {
  model::Workspace ws(panda());
  log::JointLog lg;
  lg.meta.name = "synthetic";
  lg.meta.dof = 7;
  lg.layout.dof = 7;
  lg.layout.set_channel(log::Channel::tau_J, true);
  lg.samples.resize(lg.layout, rows);
  for (int k = 0; k < rows; ++k) {
    const Sample s = make_sample(ws, Trajectory{}, k * dt);
    lg.samples.t[k] = s.t;
    lg.samples[log::Channel::q].row(k) = s.q.transpose();
    lg.samples[log::Channel::dq].row(k) = s.dq.transpose();
    lg.samples[log::Channel::tau_J].row(k) = s.tau_J.transpose();
  }
  return lg;
}

}  // namespace dteach::estimator::testing
