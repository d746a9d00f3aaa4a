// RobotModel: URDF (urdfdom) -> KDL chain in our own code, plus the joint calibration.
#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <kdl/chain.hpp>
#include <kdl/frames.hpp>
#include <kdl/joint.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <kdl/rotationalinertia.hpp>
#include <kdl/segment.hpp>
#include <mutex>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/validate.hpp"
#include "impl.hpp"
#include "inertia_check.hpp"

namespace dteach::model {

namespace {

/// A name from a URDF or calibration file (or the command line) in a one-line message.
std::string quote_name(std::string_view name) { return "'" + display_value(name) + "'"; }

std::string chain_desc(const std::string& base_link, const std::string& tip_link) {
  return quote_name(base_link) + " -> " + quote_name(tip_link);
}

// urdfdom reports why a document is rejected only through console_bridge; capture those
// messages so the InputError can say it on one line instead of printing to stderr.
class CaptureErrors : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level < console_bridge::CONSOLE_BRIDGE_LOG_ERROR) return;
    std::string one_line = text;
    std::replace(one_line.begin(), one_line.end(), '\n', ' ');
    if (!messages.empty()) messages += "; ";
    messages += one_line;
  }
  std::string messages;
};

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& xml, const std::string& origin) {
  // console_bridge's handler is process-global: serialise our parses while it is swapped.
  static std::mutex mutex;
  CaptureErrors capture;
  urdf::ModelInterfaceSharedPtr model;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    console_bridge::useOutputHandler(&capture);
    try {
      model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      capture.log(e.what(), console_bridge::CONSOLE_BRIDGE_LOG_ERROR, nullptr, 0);
    }
    console_bridge::restorePreviousOutputHandler();
  }
  // urdfdom also returns a model after an error it logged: a link whose <inertial> it could not
  // read (mass="abc", "3.58kg", "1e400") is kept without it, i.e. massless, so any error refuses.
  if (!model || !capture.messages.empty()) {
    throw InputError(origin + ": not a valid URDF" +
                     (capture.messages.empty() ? std::string() : ": " + capture.messages));
  }
  return model;
}

KDL::Frame to_kdl(const urdf::Pose& p) {
  return {KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
          KDL::Vector(p.position.x, p.position.y, p.position.z)};
}

// The link's <inertial> as a KDL inertia in the link frame (zero when absent). KDL's
// RigidBodyInertia(m, c, Ic) takes Ic about the centre of mass; an inertial frame with rpy != 0
// is handled by building the body in the inertial frame and transforming it into the link frame.
KDL::RigidBodyInertia link_inertia(const urdf::Link& link, const std::string& origin) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  Eigen::Matrix3d ic;
  ic << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
  try {
    const Validator v(origin + ": link " + quote_name(link.name) + " <inertial>");
    const Bound lo = at_least(0.0);
    if (!Validator::within(in.mass, lo, unbounded())) {
      v.fail("mass", in.mass, Validator::rule(lo, unbounded()) + " [kg]");
    }
    detail::check_inertia(v, ic, "inertia ");
  } catch (const ConfigError& e) {
    throw InputError(e.what());  // the URDF file is input, not options
  }
  const KDL::RotationalInertia kic(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  return to_kdl(in.origin) * KDL::RigidBodyInertia(in.mass, KDL::Vector::Zero(), kic);
}

const char* type_name(int type) {
  switch (type) {
    case urdf::Joint::PRISMATIC:
      return "prismatic";
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    case urdf::Joint::FIXED:
      return "fixed";
    case urdf::Joint::REVOLUTE:
      return "revolute";
    case urdf::Joint::CONTINUOUS:
      return "continuous";
    default:
      return "unknown";
  }
}

std::string known_links(const urdf::ModelInterface& m) {
  std::vector<urdf::LinkSharedPtr> links;
  m.getLinks(links);
  std::vector<std::string> names;
  names.reserve(links.size());
  for (const auto& l : links) names.push_back(display_value(l->name, 40));
  std::sort(names.begin(), names.end());
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < 20; ++i) out += (i ? ", " : "") + names[i];
  if (names.size() > 20) out += ", ...";
  return out;
}

}  // namespace

// Pimpl private constructor/destructor: the Impl type is complete only here.
RobotModel::RobotModel() : impl_(std::make_unique<Impl>()) {}
RobotModel::RobotModel(RobotModel&&) noexcept = default;
RobotModel& RobotModel::operator=(RobotModel&&) noexcept = default;
RobotModel::~RobotModel() = default;

RobotModel RobotModel::clone() const {
  RobotModel copy;
  *copy.impl_ = *impl_;
  return copy;
}

namespace {

struct Built {
  KDL::Chain chain;
  std::vector<std::string> link_names;
  std::vector<std::string> joint_names;
  std::vector<std::pair<std::string, std::string>> merged;  // fixed link -> moving link
  KDL::Frame flange = KDL::Frame::Identity();  // tip link frame in the last moving link's
};

Built build_chain(const std::string& urdf_xml, const std::string& base_link,
                  const std::string& tip_link, const std::string& origin) {
  const urdf::ModelInterfaceSharedPtr model = parse_urdf(urdf_xml, origin);
  if (!model->getLink(base_link)) {
    throw InputError(origin + ": base link " + quote_name(base_link) +
                     " not found (links: " + known_links(*model) + ")");
  }
  urdf::LinkConstSharedPtr link = model->getLink(tip_link);
  if (!link) {
    throw InputError(origin + ": tip link " + quote_name(tip_link) +
                     " not found (links: " + known_links(*model) + ")");
  }
  // Walk tip -> base through parent joints, then process base -> tip.
  std::vector<urdf::JointConstSharedPtr> path;
  while (link->name != base_link) {
    if (!link->parent_joint) {
      throw InputError(origin + ": base link " + quote_name(base_link) +
                       " is not an ancestor of tip link " + quote_name(tip_link));
    }
    // urdfdom accepts links whose parents form a loop: a path longer than the joint count is one
    // (found by fuzzing: the walk never ended).
    if (path.size() >= model->joints_.size()) {
      throw InputError(origin + ": the parents of link " + quote_name(tip_link) +
                       " form a loop (joint " + quote_name(link->parent_joint->name) + " again)");
    }
    path.push_back(link->parent_joint);
    const std::string parent = link->parent_joint->parent_link_name;
    link = model->getLink(parent);
    if (!link) {
      throw InputError(origin + ": joint " + quote_name(path.back()->name) + " names parent link " +
                       quote_name(parent) + ", which does not exist");
    }
  }
  std::reverse(path.begin(), path.end());

  Built b;
  std::vector<KDL::Segment> segments;
  std::vector<KDL::RigidBodyInertia> inertias;
  // Pose of the current link frame in the tip frame of the last movable segment (or the base).
  KDL::Frame pending = KDL::Frame::Identity();
  for (const auto& joint : path) {
    const urdf::LinkConstSharedPtr child = model->getLink(joint->child_link_name);
    const std::string jw = origin + ": joint " + quote_name(joint->name);
    const KDL::Frame o = to_kdl(joint->parent_to_joint_origin_transform);
    const KDL::RigidBodyInertia inertia = link_inertia(*child, origin);
    if (joint->type == urdf::Joint::FIXED) {
      pending = pending * o;
      // Links fixed to the base do not move and never enter the dynamics.
      if (!segments.empty()) {
        inertias.back() = inertias.back() + pending * inertia;
        b.merged.emplace_back(child->name, b.link_names.back());
      }
      continue;
    }
    if (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::CONTINUOUS) {
      throw InputError(jw + " is " + type_name(joint->type) +
                       ": only revolute, continuous and fixed joints are supported");
    }
    if (joint->mimic) throw InputError(jw + " is a mimic joint: not supported");
    KDL::Vector axis(joint->axis.x, joint->axis.y, joint->axis.z);
    const double norm = axis.Norm();
    if (!std::isfinite(norm) || norm < 1e-12) throw InputError(jw + ": axis has zero length");
    axis = axis / norm;
    // URDF: the joint frame is the child link frame, the axis is given in it. KDL: the segment's
    // joint rotates about an axis given in the parent (previous tip) frame at `f.p`, and the tip
    // frame at q = 0 is `f`; so the segment's tip frame is the child link frame.
    const KDL::Frame f = pending * o;
    segments.emplace_back(child->name,
                          KDL::Joint(joint->name, f.p, f.M * axis, KDL::Joint::RotAxis), f);
    inertias.push_back(inertia);
    b.link_names.push_back(child->name);
    b.joint_names.push_back(joint->name);
    pending = KDL::Frame::Identity();
  }
  if (segments.empty()) {
    throw InputError(origin + ": the chain " + chain_desc(base_link, tip_link) +
                     " has no revolute or continuous joint");
  }
  b.flange = pending;  // the fixed joints after the last movable one
  for (std::size_t i = 0; i < segments.size(); ++i) {
    segments[i].setInertia(inertias[i]);
    b.chain.addSegment(segments[i]);
  }
  return b;
}

// The calibration must describe exactly the chain's movable joints, in chain order.
void check_calibration(const Built& b, const Calibration& calibration,
                       const std::string& calibration_origin, const std::string& chain_desc) {
  try {
    calibration.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(calibration_origin + ": " + e.what());
  }
  if (calibration.joints.size() != b.joint_names.size()) {
    throw InputError(calibration_origin + ": " + std::to_string(calibration.joints.size()) +
                     " calibration joints but the chain " + chain_desc + " has " +
                     std::to_string(b.joint_names.size()) + " movable joints");
  }
  for (std::size_t i = 0; i < b.joint_names.size(); ++i) {
    if (calibration.joints[i].name != b.joint_names[i]) {
      throw InputError(calibration_origin + ": calibration joint " + std::to_string(i + 1) +
                       " is " + quote_name(calibration.joints[i].name) + " but movable joint " +
                       std::to_string(i + 1) + " of the chain " + chain_desc + " is " +
                       quote_name(b.joint_names[i]));
    }
  }
}

// Rebuilds `chain` from `base` with each segment's inertia = the URDF's, or the calibration's
// override for that link. Link names must be moving links of the chain.
KDL::Chain apply_links(const KDL::Chain& base, const std::vector<KDL::RigidBodyInertia>& urdf,
                       const std::vector<std::string>& link_names, const Calibration& calibration,
                       const std::string& origin) {
  std::vector<KDL::RigidBodyInertia> inertias = urdf;
  for (std::size_t k = 0; k < calibration.links.size(); ++k) {
    const LinkInertial& l = calibration.links[k];
    const auto it = std::find(link_names.begin(), link_names.end(), l.name);
    if (it == link_names.end()) {
      std::string known;
      for (std::size_t i = 0; i < link_names.size(); ++i) {
        known += (i ? ", " : "") + display_value(link_names[i], 40);
      }
      throw InputError(origin + ": calibration link " + std::to_string(k + 1) + " " +
                       quote_name(l.name) + " is not a moving link of the chain (known: " + known +
                       ")");
    }
    const Eigen::Matrix3d& i = l.inertia;
    inertias[static_cast<std::size_t>(it - link_names.begin())] = KDL::RigidBodyInertia(
        l.mass, KDL::Vector(l.com(0), l.com(1), l.com(2)),
        KDL::RotationalInertia(i(0, 0), i(1, 1), i(2, 2), i(0, 1), i(0, 2), i(1, 2)));
  }
  KDL::Chain chain;
  for (unsigned int s = 0; s < base.getNrOfSegments(); ++s) {
    KDL::Segment seg = base.getSegment(s);
    seg.setInertia(inertias[s]);
    chain.addSegment(seg);
  }
  return chain;
}

// Deduced type: RobotModel::Impl is private, members pass *impl_ in.
template <class ImplT>
void fill(ImplT& impl, Built&& b, Calibration&& calibration, const std::string& origin) {
  for (unsigned int s = 0; s < b.chain.getNrOfSegments(); ++s) {
    impl.urdf_inertias.push_back(b.chain.getSegment(s).getInertia());
  }
  impl.chain = calibration.links.empty()
                   ? std::move(b.chain)
                   : apply_links(b.chain, impl.urdf_inertias, b.link_names, calibration, origin);
  impl.link_names = std::move(b.link_names);
  impl.merged = std::move(b.merged);
  impl.flange = b.flange;
  impl.calibration = std::move(calibration);
}

}  // namespace

RobotModel RobotModel::from_urdf(const std::string& urdf_xml, const std::string& base_link,
                                 const std::string& tip_link, Calibration calibration,
                                 const std::string& origin) {
  Built b = build_chain(urdf_xml, base_link, tip_link, origin);
  check_calibration(b, calibration, origin, chain_desc(base_link, tip_link));
  RobotModel m;
  fill(*m.impl_, std::move(b), std::move(calibration), origin);
  return m;
}

RobotModel RobotModel::from_files(const std::filesystem::path& urdf,
                                  const std::filesystem::path& calibration,
                                  const std::string& base_link, const std::string& tip_link) {
  Calibration c = load_calibration(calibration);
  Built b = build_chain(read_text_file(urdf, "URDF file"), base_link, tip_link,
                        "file '" + urdf.string() + "'");
  check_calibration(b, c, "file '" + calibration.string() + "'", chain_desc(base_link, tip_link));
  RobotModel m;
  fill(*m.impl_, std::move(b), std::move(c), "file '" + calibration.string() + "'");
  return m;
}

RobotModel RobotModel::panda() {
  const std::string urdf_origin = "embedded calibration/panda.urdf";
  const std::string yaml_origin = "embedded calibration/panda.yaml";
  Calibration c = parse_calibration(detail::panda_yaml(), yaml_origin);
  Built b = build_chain(detail::panda_urdf(), "panda_link0", "panda_link8", urdf_origin);
  check_calibration(b, c, yaml_origin, chain_desc("panda_link0", "panda_link8"));
  RobotModel m;
  fill(*m.impl_, std::move(b), std::move(c), yaml_origin);
  return m;
}

RobotModel RobotModel::with_calibration(Calibration calibration, const std::string& origin) const {
  Built b;
  b.chain = impl_->chain;  // geometry; the inertias are replaced below
  b.link_names = impl_->link_names;
  b.merged = impl_->merged;
  b.flange = impl_->flange;
  for (unsigned int s = 0; s < impl_->chain.getNrOfSegments(); ++s) {
    b.joint_names.push_back(impl_->chain.getSegment(s).getJoint().getName());
  }
  check_calibration(b, calibration, origin, "of this model");
  RobotModel m;
  m.impl_->gravity = impl_->gravity;
  m.impl_->urdf_inertias = impl_->urdf_inertias;
  m.impl_->chain = apply_links(b.chain, impl_->urdf_inertias, b.link_names, calibration, origin);
  m.impl_->link_names = std::move(b.link_names);
  m.impl_->merged = std::move(b.merged);
  m.impl_->flange = b.flange;
  m.impl_->calibration = std::move(calibration);
  return m;
}

LinkInertial RobotModel::link_inertial(int link) const {
  if (link < 0 || link >= dof()) {
    throw InputError("RobotModel::link_inertial: link index " + std::to_string(link) +
                     " is outside 0.." + std::to_string(dof() - 1));
  }
  const KDL::RigidBodyInertia& in =
      impl_->chain.getSegment(static_cast<unsigned int>(link)).getInertia();
  LinkInertial l;
  l.name = impl_->link_names[static_cast<std::size_t>(link)];
  l.mass = in.getMass();
  const KDL::Vector c = in.getCOG();
  l.com = Eigen::Vector3d(c.x(), c.y(), c.z());
  // KDL keeps the rotational inertia about the frame origin; shift it to the CoM (parallel axes).
  const KDL::RotationalInertia io = in.getRotationalInertia();
  Eigen::Matrix3d i_o;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) i_o(r, k) = io.data[3 * r + k];
  }
  l.inertia = i_o - l.mass * (l.com.squaredNorm() * Eigen::Matrix3d::Identity() -
                              l.com * l.com.transpose());
  l.inertia = 0.5 * (l.inertia + l.inertia.transpose()).eval();
  return l;
}

Eigen::Isometry3d RobotModel::flange() const {
  const KDL::Frame& f = impl_->flange;
  Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) x.linear()(r, c) = f.M(r, c);
    x.translation()(r) = f.p(r);
  }
  return x;
}

int RobotModel::dof() const noexcept { return static_cast<int>(impl_->chain.getNrOfJoints()); }

const Calibration& RobotModel::calibration() const noexcept { return impl_->calibration; }

const std::vector<std::string>& RobotModel::link_names() const noexcept {
  return impl_->link_names;
}

int RobotModel::link_index(const std::string& link) const {
  const auto& names = impl_->link_names;
  const auto it = std::find(names.begin(), names.end(), link);
  if (it != names.end()) return static_cast<int>(it - names.begin());
  for (const auto& [fixed, moving] : impl_->merged) {
    if (fixed == link) {
      throw ConfigError("link " + quote_name(link) + " is rigidly attached to " +
                        quote_name(moving) +
                        " (fixed joints are merged): use that link, with the point in its frame");
    }
  }
  std::string known;
  for (std::size_t i = 0; i < names.size(); ++i) {
    known += (i ? ", " : "") + display_value(names[i], 40);
  }
  throw ConfigError("link " + quote_name(link) + " is not a moving link of the chain (known: " +
                    known + ")");
}

const Eigen::Vector3d& RobotModel::gravity() const noexcept { return impl_->gravity; }

const KDL::Chain& RobotModel::chain() const noexcept { return impl_->chain; }

}  // namespace dteach::model
