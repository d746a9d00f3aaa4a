#pragma once
// Private to dteach_model: the state behind RobotModel (robot_model.cpp, embedded.cpp).
#include <kdl/chain.hpp>
#include <kdl/rigidbodyinertia.hpp>
#include <string>
#include <utility>
#include <vector>

#include "dteach/model/model.hpp"

namespace dteach::model {

struct RobotModel::Impl {
  // One segment per movable joint; fixed joints are merged, so segment i's tip frame is the frame
  // of link_names[i] and segment i carries joint i.
  KDL::Chain chain;
  Calibration calibration;
  std::vector<std::string> link_names;
  // The URDF's inertia of each moving link (merged fixed links included), before any
  // calibration override: with_calibration() starts again from these.
  std::vector<KDL::RigidBodyInertia> urdf_inertias;
  // Links merged through fixed joints -> the moving link they are rigidly attached to (used to
  // explain link_index() errors).
  std::vector<std::pair<std::string, std::string>> merged;
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};
  // The tip link frame (the flange) in the last moving link's frame: the fixed joints after the
  // last movable one.
  KDL::Frame flange = KDL::Frame::Identity();
};

namespace detail {
// The default Panda files, embedded at build time from calibration/ (generated embedded.cpp).
const char* panda_urdf() noexcept;
const char* panda_yaml() noexcept;
}  // namespace detail

}  // namespace dteach::model
