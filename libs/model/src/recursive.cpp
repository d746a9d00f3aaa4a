// Fused recursive dynamics (see recursive.hpp). Every vector of link i is in link i's frame.
#include "dteach/model/recursive.hpp"

#include <cmath>
#include <optional>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/segment.hpp>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::model {

namespace {

Eigen::Vector3d eig(const KDL::Vector& v) { return {v.x(), v.y(), v.z()}; }

Eigen::Matrix3d eig(const KDL::Rotation& r) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) m(i, k) = r(i, k);
  }
  return m;
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

}  // namespace

RecursiveDynamics::RecursiveDynamics(const RobotModel& model) : gravity_(model.gravity()) {
  const KDL::Chain& chain = model.chain();
  const unsigned ns = chain.getNrOfSegments();
  if (ns != chain.getNrOfJoints()) {
    throw Error("RecursiveDynamics: the chain has fixed segments (" + std::to_string(ns) +
                " segments, " + std::to_string(chain.getNrOfJoints()) + " joints)");
  }
  links_.resize(ns);
  for (unsigned s = 0; s < ns; ++s) {
    const KDL::Segment& seg = chain.getSegment(s);
    const KDL::Joint& joint = seg.getJoint();
    const KDL::Frame x0 = seg.pose(0.0);
    Link& l = links_[s];
    l.r0 = eig(x0.M);
    l.p = eig(x0.p);
    // KDL gives the axis and its point in the parent frame; URDF chains put the point at the
    // tip frame's origin, which is what the recursions below assume.
    const Eigen::Vector3d offset = l.r0.transpose() * (eig(joint.JointOrigin()) - l.p);
    if (joint.getType() != KDL::Joint::RotAxis || offset.norm() > 1e-12) {
      throw Error("RecursiveDynamics: joint '" + joint.getName() +
                  "' is not a revolute joint about an axis through its link frame's origin");
    }
    l.z = (l.r0.transpose() * eig(joint.JointAxis())).normalized();
    // An URDF axis "0 0 1" comes back from the parent frame within round-off of e_z; snap it so
    // that rotations() can take the short path.
    l.z_is_unit_z = (l.z - Eigen::Vector3d::UnitZ()).norm() < 1e-12;
    if (l.z_is_unit_z) l.z = Eigen::Vector3d::UnitZ();
    l.zzt = l.z * l.z.transpose();
    l.zx = cross_matrix(l.z);
    LinkInertial in = model.link_inertial(static_cast<int>(s));
    // The payload is rigidly attached to the flange, i.e. to the last moving link.
    const std::optional<Payload>& payload = model.calibration().payload;
    if (payload && s + 1 == ns) in = with_payload(in, *payload, model.flange());
    l.mass = in.mass;
    l.c = in.com;
    l.inertia_com = in.inertia;
    l.inertia_orig = in.inertia + in.mass * (in.com.squaredNorm() * Eigen::Matrix3d::Identity() -
                                             in.com * in.com.transpose());
  }
  for (auto* v : {&frames_.r, &frames_.world_r, &gravity_r_, &ci_}) v->resize(ns);
  for (auto* v : {&frames_.world_p, &w_, &dw_, &a_, &f_, &n_, &ch_}) v->resize(ns);
  cm_.resize(ns);
  // Point queries before the first pose pass see the frames at q = 0, not uninitialized memory.
  rotations(JointVector::Zero(static_cast<Eigen::Index>(ns)), frames_.r);
  world_frames();
}

void RecursiveDynamics::check(const char* fn, const char* arg, Eigen::Index size) const {
  if (size != static_cast<Eigen::Index>(links_.size())) {
    throw InputError(std::string("RecursiveDynamics::") + fn + ": " + arg + " has " +
                     std::to_string(size) + " entries, the model has " +
                     std::to_string(links_.size()) + " joints");
  }
}

void RecursiveDynamics::check_link(const char* fn, int link) const {
  if (link < 0 || link >= dof()) {
    throw InputError(std::string("RecursiveDynamics::") + fn + ": link index " +
                     std::to_string(link) + " is outside 0.." + std::to_string(dof() - 1));
  }
}

void RecursiveDynamics::rotations(const JointVector& q,
                                  std::vector<Eigen::Matrix3d>& r) const noexcept {
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const Link& l = links_[i];
    const double qi = q[static_cast<Eigen::Index>(i)];
    const double c = std::cos(qi);
    const double s = std::sin(qi);
    if (l.z_is_unit_z) {
      // r0 Rot_z(q): two columns mix, the third is r0's (every URDF axis "0 0 1").
      r[i].col(0) = c * l.r0.col(0) + s * l.r0.col(1);
      r[i].col(1) = c * l.r0.col(1) - s * l.r0.col(0);
      r[i].col(2) = l.r0.col(2);
    } else {
      // Rodrigues: rotation by q about z.
      const Eigen::Matrix3d rq = c * Eigen::Matrix3d::Identity() + s * l.zx + (1.0 - c) * l.zzt;
      r[i].noalias() = l.r0 * rq;
    }
  }
}

void RecursiveDynamics::world_frames() noexcept {
  Eigen::Matrix3d wr = Eigen::Matrix3d::Identity();
  Eigen::Vector3d wp = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    wp += wr * links_[i].p;
    wr = (wr * frames_.r[i]).eval();
    frames_.world_r[i] = wr;
    frames_.world_p[i] = wp;
  }
}

void RecursiveDynamics::newton_euler(const std::vector<Eigen::Matrix3d>& r, const JointVector* dq,
                                     const JointVector* ddq, bool with_gravity,
                                     JointVector& tau) noexcept {
  const std::size_t n = links_.size();
  // Outward: angular velocity w, angular acceleration dw, linear acceleration a of the frame
  // origin (on the joint axis). Gravity enters as an upward acceleration of the base.
  Eigen::Vector3d w_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d dw_p = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_p = with_gravity ? Eigen::Vector3d(-gravity_) : Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Link& l = links_[i];
    const auto idx = static_cast<Eigen::Index>(i);
    const double qd = dq != nullptr ? (*dq)[idx] : 0.0;
    const double qdd = ddq != nullptr ? (*ddq)[idx] : 0.0;
    const Eigen::Matrix3d& rt = r[i];  // parent <- link; its transpose maps parent to link
    const Eigen::Vector3d a_parent = a_p + dw_p.cross(l.p) + w_p.cross(w_p.cross(l.p));
    a_[i].noalias() = rt.transpose() * a_parent;
    const Eigen::Vector3d w_in = rt.transpose() * w_p;
    w_[i] = w_in + qd * l.z;
    dw_[i].noalias() = rt.transpose() * dw_p;
    dw_[i] += w_in.cross(qd * l.z) + qdd * l.z;
    w_p = w_[i];
    dw_p = dw_[i];
    a_p = a_[i];
  }
  // Inward: force f and moment n (about the frame origin) that the parent exerts on the subtree.
  Eigen::Vector3d f_c = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_c = Eigen::Vector3d::Zero();
  for (std::size_t i = n; i-- > 0;) {
    const Link& l = links_[i];
    const Eigen::Vector3d acc_com = a_[i] + dw_[i].cross(l.c) + w_[i].cross(w_[i].cross(l.c));
    const Eigen::Vector3d force = l.mass * acc_com;
    Eigen::Vector3d moment = l.inertia_com * dw_[i] + w_[i].cross(l.inertia_com * w_[i]);
    moment += l.c.cross(force);
    Eigen::Vector3d f = force;
    if (i + 1 < n) {
      const Eigen::Vector3d fc = r[i + 1] * f_c;  // child's force in this frame
      f += fc;
      moment += r[i + 1] * n_c + links_[i + 1].p.cross(fc);
    }
    tau[static_cast<Eigen::Index>(i)] = l.z.dot(moment);
    f_c = f;
    n_c = moment;
  }
}

void RecursiveDynamics::gravity_only(const std::vector<Eigen::Matrix3d>& r,
                                     JointVector& g) noexcept {
  // Newton-Euler at rest: only the base's upward acceleration propagates, each link's force is
  // m a, its moment about its origin c x m a.
  const std::size_t n = links_.size();
  Eigen::Vector3d a_p = -gravity_;
  for (std::size_t i = 0; i < n; ++i) {
    a_[i].noalias() = r[i].transpose() * a_p;
    a_p = a_[i];
  }
  Eigen::Vector3d f_c = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_c = Eigen::Vector3d::Zero();
  for (std::size_t i = n; i-- > 0;) {
    const Link& l = links_[i];
    const Eigen::Vector3d force = l.mass * a_[i];
    Eigen::Vector3d moment = l.c.cross(force);
    Eigen::Vector3d f = force;
    if (i + 1 < n) {
      const Eigen::Vector3d fc = r[i + 1] * f_c;
      f += fc;
      moment += r[i + 1] * n_c + links_[i + 1].p.cross(fc);
    }
    g[static_cast<Eigen::Index>(i)] = l.z.dot(moment);
    f_c = f;
    n_c = moment;
  }
}

void RecursiveDynamics::composite_inertia(Eigen::MatrixXd& m) noexcept {
  const std::size_t n = links_.size();
  // Composite body of the subtree from link i outward, in frame i: mass cm, first moment ch
  // (mass times centre of mass) and rotational inertia ci about the frame origin. Moving a body
  // (mass m, first moment h', inertia I') by rotation R and offset p:
  //   h = R h' + m p,  I = R I' R^T - m [p]x[p]x - [p]x[R h']x - [R h']x[p]x.
  for (std::size_t i = n; i-- > 0;) {
    const Link& l = links_[i];
    cm_[i] = l.mass;
    ch_[i] = l.mass * l.c;
    ci_[i] = l.inertia_orig;
    if (i + 1 < n) {
      const Eigen::Matrix3d& rc = frames_.r[i + 1];
      const Eigen::Vector3d& p = links_[i + 1].p;
      const double mc = cm_[i + 1];
      const Eigen::Vector3d hr = rc * ch_[i + 1];
      const Eigen::Matrix3d px = cross_matrix(p);
      const Eigen::Matrix3d hx = cross_matrix(hr);
      cm_[i] += mc;
      ch_[i] += hr + mc * p;
      ci_[i] += rc * ci_[i + 1] * rc.transpose() - mc * px * px - px * hx - hx * px;
    }
  }
  // Column i: the spatial force that a unit velocity of joint i alone needs from the composite
  // body i (moment I z, force z x h about frame i's origin), carried inward to each joint j < i.
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& z = links_[i].z;
    Eigen::Vector3d mo = ci_[i] * z;
    Eigen::Vector3d fo = z.cross(ch_[i]);
    const auto ii = static_cast<Eigen::Index>(i);
    m(ii, ii) = z.dot(mo);
    for (std::size_t j = i; j-- > 0;) {
      const Eigen::Matrix3d& rc = frames_.r[j + 1];
      fo = (rc * fo).eval();
      mo = (rc * mo).eval() + links_[j + 1].p.cross(fo);
      const auto jj = static_cast<Eigen::Index>(j);
      m(jj, ii) = links_[j].z.dot(mo);
      m(ii, jj) = m(jj, ii);
    }
  }
}

void RecursiveDynamics::mass_and_bias(const JointVector& q, const JointVector& dq,
                                      Eigen::MatrixXd& m, JointVector& h, bool with_gravity) {
  check("mass_and_bias", "q", q.size());
  check("mass_and_bias", "dq", dq.size());
  const auto n = static_cast<Eigen::Index>(links_.size());
  m.resize(n, n);
  h.resize(n);
  rotations(q, frames_.r);
  world_frames();
  newton_euler(frames_.r, &dq, nullptr, with_gravity, h);
  composite_inertia(m);
}

void RecursiveDynamics::mass_matrix(const JointVector& q, Eigen::MatrixXd& m) {
  check("mass_matrix", "q", q.size());
  const auto n = static_cast<Eigen::Index>(links_.size());
  m.resize(n, n);
  rotations(q, frames_.r);
  world_frames();
  composite_inertia(m);
}

void RecursiveDynamics::inverse_dynamics(const JointVector& q, const JointVector& dq,
                                         const JointVector& ddq, JointVector& tau) {
  check("inverse_dynamics", "q", q.size());
  check("inverse_dynamics", "dq", dq.size());
  check("inverse_dynamics", "ddq", ddq.size());
  tau.resize(static_cast<Eigen::Index>(links_.size()));
  rotations(q, frames_.r);
  world_frames();
  newton_euler(frames_.r, &dq, &ddq, true, tau);
}

void RecursiveDynamics::gravity(const JointVector& q, JointVector& g) {
  check("gravity", "q", q.size());
  g.resize(static_cast<Eigen::Index>(links_.size()));
  rotations(q, gravity_r_);
  gravity_only(gravity_r_, g);
}

void RecursiveDynamics::coriolis(const JointVector& q, const JointVector& dq, JointVector& c) {
  check("coriolis", "q", q.size());
  check("coriolis", "dq", dq.size());
  c.resize(static_cast<Eigen::Index>(links_.size()));
  rotations(q, frames_.r);
  world_frames();
  newton_euler(frames_.r, &dq, nullptr, false, c);
}

void RecursiveDynamics::bias(const JointVector& q, const JointVector& dq, JointVector& h) {
  check("bias", "q", q.size());
  check("bias", "dq", dq.size());
  h.resize(static_cast<Eigen::Index>(links_.size()));
  rotations(q, frames_.r);
  world_frames();
  newton_euler(frames_.r, &dq, nullptr, true, h);
}

void RecursiveDynamics::kinematics(const JointVector& q) {
  check("kinematics", "q", q.size());
  rotations(q, frames_.r);
  world_frames();
}

Eigen::Vector3d RecursiveDynamics::point_position(int link, const Eigen::Vector3d& point) const {
  check_link("point_position", link);
  const auto i = static_cast<std::size_t>(link);
  return frames_.world_p[i] + frames_.world_r[i] * point;
}

void RecursiveDynamics::point_jacobian(int link, const Eigen::Vector3d& point,
                                       Eigen::Matrix<double, 3, Eigen::Dynamic>& j) const {
  check_link("point_jacobian", link);
  j.resize(3, dof());
  const Eigen::Vector3d x = point_position(link, point);
  for (int k = 0; k < dof(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (k > link) {
      j.col(k).setZero();
    } else {
      j.col(k) = (frames_.world_r[i] * links_[i].z).cross(x - frames_.world_p[i]);
    }
  }
}

Eigen::Vector3d RecursiveDynamics::position(const JointVector& q, int link,
                                            const Eigen::Vector3d& point) {
  check("position", "q", q.size());
  check_link("position", link);
  rotations(q, frames_.r);
  world_frames();
  return point_position(link, point);
}

void RecursiveDynamics::jacobian(const JointVector& q, int link, const Eigen::Vector3d& point,
                                 Eigen::MatrixXd& j) {
  check("jacobian", "q", q.size());
  check_link("jacobian", link);
  rotations(q, frames_.r);
  world_frames();
  j.resize(6, dof());
  const Eigen::Vector3d x = point_position(link, point);
  for (int k = 0; k < dof(); ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (k > link) {
      j.col(k).setZero();
    } else {
      // Revolute joint k: the point moves with (axis x lever), the frame turns about the axis.
      const Eigen::Vector3d axis = frames_.world_r[i] * links_[i].z;
      j.col(k).head<3>() = axis.cross(x - frames_.world_p[i]);
      j.col(k).tail<3>() = axis;
    }
  }
}

}  // namespace dteach::model
