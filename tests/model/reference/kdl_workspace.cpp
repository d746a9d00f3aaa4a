// The KDL reference (see kdl_workspace.hpp): preallocated KDL solvers and buffers; dynamics calls
// do not allocate.
#include "dteach/model/kdl_workspace.hpp"

#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/jntspaceinertiamatrix.hpp>
#include <string>

#include "dteach/core/error.hpp"

namespace dteach::model {

struct Workspace::Impl {
  // A private copy of the chain: KDL joints cache their last pose in mutable members, so solvers
  // of two workspaces must not share one chain across threads. Declared first: the solvers below
  // keep a reference to it (and Impl never moves, it lives behind a unique_ptr).
  KDL::Chain chain;
  unsigned int n;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  KDL::ChainFkSolverPos_recursive fk;
  KDL::ChainJntToJacSolver jac_solver;
  KDL::JntArray q, dq, ddq, out;
  KDL::JntSpaceInertiaMatrix mass;
  KDL::Jacobian jac;
  KDL::Wrenches no_wrench;  // zero external wrench per segment for the RNE
  KDL::Frame frame;

  static KDL::Vector to_kdl(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

  explicit Impl(const RobotModel& model)
      : chain(model.chain()),
        n(chain.getNrOfJoints()),
        dyn(chain, to_kdl(model.gravity())),
        rne(chain, to_kdl(model.gravity())),
        fk(chain),
        jac_solver(chain),
        q(n),
        dq(n),
        ddq(n),
        out(n),
        mass(static_cast<int>(n)),
        jac(n),
        no_wrench(chain.getNrOfSegments(), KDL::Wrench::Zero()) {}

  // Size checks are one comparison; the message is built only on the error path.
  void check(const char* fn, const char* arg, Eigen::Index size) const {
    if (size != static_cast<Eigen::Index>(n)) {
      throw InputError(std::string("Workspace::") + fn + ": " + arg + " has " +
                       std::to_string(size) + " entries, the model has " + std::to_string(n) +
                       " joints");
    }
  }
  void check_link(const char* fn, int link) const {
    if (link < 0 || link >= static_cast<int>(chain.getNrOfSegments())) {
      throw InputError(std::string("Workspace::") + fn + ": link index " + std::to_string(link) +
                       " is outside 0.." + std::to_string(chain.getNrOfSegments() - 1));
    }
  }
  static void ok(const char* fn, int code) {
    // KDL solvers return negative codes only for size mismatches, which check() rules out.
    if (code < 0)
      throw Error(std::string("Workspace::") + fn + ": KDL solver error " + std::to_string(code));
  }
};

Workspace::Workspace(const RobotModel& model) : impl_(std::make_unique<Impl>(model)) {}
Workspace::Workspace(Workspace&&) noexcept = default;
Workspace::~Workspace() = default;

// Outputs are resized to the model's size; Eigen's resize() to the current size is a no-op, so
// after the first call with a given output object nothing is allocated.

void Workspace::gravity(const JointVector& q, JointVector& g) {
  Impl& w = *impl_;
  w.check("gravity", "q", q.size());
  w.q.data = q;
  Impl::ok("gravity", w.dyn.JntToGravity(w.q, w.out));
  g = w.out.data;
}

void Workspace::mass_matrix(const JointVector& q, Eigen::MatrixXd& m) {
  Impl& w = *impl_;
  w.check("mass_matrix", "q", q.size());
  w.q.data = q;
  Impl::ok("mass_matrix", w.dyn.JntToMass(w.q, w.mass));
  m = w.mass.data;
}

void Workspace::coriolis(const JointVector& q, const JointVector& dq, JointVector& c) {
  Impl& w = *impl_;
  w.check("coriolis", "q", q.size());
  w.check("coriolis", "dq", dq.size());
  w.q.data = q;
  w.dq.data = dq;
  Impl::ok("coriolis", w.dyn.JntToCoriolis(w.q, w.dq, w.out));
  c = w.out.data;
}

void Workspace::bias(const JointVector& q, const JointVector& dq, JointVector& h) {
  Impl& w = *impl_;
  w.check("bias", "q", q.size());
  w.check("bias", "dq", dq.size());
  w.q.data = q;
  w.dq.data = dq;
  // Inverse dynamics with ddq = 0 is exactly C(q, dq) dq + g(q): one RNE pass instead of
  // JntToCoriolis + JntToGravity (two passes), see ../shared/notes/kdl.md.
  w.ddq.data.setZero();
  Impl::ok("bias", w.rne.CartToJnt(w.q, w.dq, w.ddq, w.no_wrench, w.out));
  h = w.out.data;
}

void Workspace::inverse_dynamics(const JointVector& q, const JointVector& dq,
                                 const JointVector& ddq, JointVector& tau) {
  Impl& w = *impl_;
  w.check("inverse_dynamics", "q", q.size());
  w.check("inverse_dynamics", "dq", dq.size());
  w.check("inverse_dynamics", "ddq", ddq.size());
  w.q.data = q;
  w.dq.data = dq;
  w.ddq.data = ddq;
  Impl::ok("inverse_dynamics", w.rne.CartToJnt(w.q, w.dq, w.ddq, w.no_wrench, w.out));
  tau = w.out.data;
}

Eigen::Vector3d Workspace::position(const JointVector& q, int link, const Eigen::Vector3d& point) {
  Impl& w = *impl_;
  w.check("position", "q", q.size());
  w.check_link("position", link);
  w.q.data = q;
  // Segment `link` is the last one included: its tip frame is the link's frame.
  Impl::ok("position", w.fk.JntToCart(w.q, w.frame, link + 1));
  const KDL::Vector p = w.frame * Impl::to_kdl(point);
  return {p.x(), p.y(), p.z()};
}

void Workspace::jacobian(const JointVector& q, int link, const Eigen::Vector3d& point,
                         Eigen::MatrixXd& j) {
  Impl& w = *impl_;
  w.check("jacobian", "q", q.size());
  w.check_link("jacobian", link);
  w.q.data = q;
  // KDL's Jacobian up to segment `link` (later columns are zero), reference point = that
  // segment's tip origin, base frame. Move the reference point to `point`: the offset from the
  // tip origin to the point, expressed in the base frame.
  Impl::ok("jacobian", w.jac_solver.JntToJac(w.q, w.jac, link + 1));
  Impl::ok("jacobian", w.fk.JntToCart(w.q, w.frame, link + 1));
  w.jac.changeRefPoint(w.frame.M * Impl::to_kdl(point));
  j = w.jac.data;
}

}  // namespace dteach::model
