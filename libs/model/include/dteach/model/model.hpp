#pragma once
/// Robot model: kinematic tree from a URDF (urdfdom, converted to an Orocos KDL chain in our own
/// code) plus a YAML joint calibration. Dynamics: model::RecursiveDynamics (recursive.hpp), a
/// preallocated per-thread engine built from the model.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/types.hpp"

namespace KDL {
class Chain;
}

namespace dteach::model {

/// Per-joint parameters that a URDF does not carry (flexible joint, friction, limits, sensor).
struct JointCalibration {
  std::string name;                ///< URDF joint name
  double motor_inertia = 0.0;      ///< B, motor rotor inertia reflected through the gear [kg m^2]
  double stiffness = 0.0;          ///< K, transmission stiffness [Nm/rad]
  double damping = 0.0;            ///< D, transmission damping [Nm s/rad]
  double coulomb = 0.0;            ///< Coulomb friction [Nm]
  double viscous = 0.0;            ///< viscous friction [Nm s/rad]
  double offset = 0.0;             ///< constant friction offset [Nm]
  double stribeck_torque = 0.0;    ///< extra static friction at zero speed [Nm]; 0 = no Stribeck
  double stribeck_velocity = 0.1;  ///< Stribeck velocity [rad/s]
  /// Smooth sigmoid model of Gaz et al. 2019 (used when phi1 != 0, instead of coulomb/viscous):
  /// tau_f = phi1 / (1 + exp(-phi2 (v + phi3))) - phi1 / (1 + exp(-phi2 phi3))
  double phi1 = 0.0;          ///< [Nm]
  double phi2 = 0.0;          ///< [s/rad]
  double phi3 = 0.0;          ///< [rad/s]
  /// Share of the friction acting on the link side of the joint torque sensor [-], in [0, 1]
  /// (docs/model.md, "Friction"): tau_f,link = share tau_f(dq), seen in tau_J; tau_f,motor =
  /// (1 - share) tau_f(dtheta), behind the sensor. 1 (the default): all on the link side, as Gaz
  /// et al. 2019 identified the Panda's from measured tau_J.
  double friction_link_share = 1.0;
  double q_min = 0.0;         ///< [rad]
  double q_max = 0.0;         ///< [rad]
  double dq_max = 0.0;        ///< [rad/s]
  double tau_max = 0.0;       ///< [Nm]
  double torque_noise = 0.0;  ///< standard deviation of the joint torque sensor noise [Nm]
};

/// Inertial parameters of one moving link (an identified calibration's `model.links`), replacing
/// the URDF's for that link, including whatever fixed joints merged into it.
struct LinkInertial {
  std::string name;                               ///< moving link name (RobotModel::link_names())
  double mass = 0.0;                              ///< [kg], > 0
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< centre of mass in the link frame [m]
  /// Inertia about the centre of mass, link-frame axes [kg m^2]: symmetric, principal moments
  /// >= 0 and each <= the sum of the other two (physically consistent).
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
};

/// A load rigidly attached to the flange, as libfranka describes one (`m_load`, `F_x_Cload`,
/// `I_load`): everything in the flange frame, which is the chain's tip link frame (the Panda:
/// panda_link8, 0.107 m along link 7's z axis). docs/model.md "Payload".
struct Payload {
  std::string name;  ///< label for reports and provenance (e.g. "franka-hand"); may be empty
  double mass = 0.0;                              ///< [kg], >= 0
  Eigen::Vector3d com = Eigen::Vector3d::Zero();  ///< centre of mass in the flange frame [m]
  /// Inertia about the centre of mass, flange-frame axes [kg m^2]; zero = a point mass.
  /// Symmetric, principal moments >= 0 and each <= the sum of the other two.
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  /// ConfigError "payload <field> = <value>: <rule>" (mass >= 0, finite CoM, physical inertia).
  void validate() const;
  /// One line: "franka-hand: 0.73 kg, CoM (x, y, z) m in the flange frame[, inertia ...]".
  [[nodiscard]] std::string describe() const;
};

/// The shipped payload presets, by name: `franka-hand` (the Franka Hand, as
/// calibration/payloads/franka-hand.yaml; sources in docs/model.md). nullopt for another name.
[[nodiscard]] std::optional<Payload> payload_preset(std::string_view name);
/// The preset names, for messages and --help.
[[nodiscard]] std::vector<std::string> payload_presets();
/// A payload file: a top-level `payload:` map (keys name, mass, com, inertia as in the
/// calibration's `model.payload`). InputError naming the file and key.
[[nodiscard]] Payload load_payload(const std::filesystem::path& file);
[[nodiscard]] Payload parse_payload(const std::string& yaml_text, const std::string& origin);
/// YAML text of a payload file holding `p` (parse_payload reads it back bit for bit).
[[nodiscard]] std::string to_yaml(const Payload& p);
/// `link` (mass, CoM and inertia about the CoM in the link frame) with `p` rigidly attached at
/// `flange` (the flange frame's pose in the link frame): the combined body, in the link frame.
[[nodiscard]] LinkInertial with_payload(const LinkInertial& link, const Payload& p,
                                        const Eigen::Isometry3d& flange);

/// Joint calibration of a robot (`calibration/*.yaml`, section `model:`).
struct Calibration {
  std::string robot;   ///< e.g. "panda"
  std::string source;  ///< where the numbers come from
  std::vector<JointCalibration> joints;
  /// Optional link inertial overrides (e.g. from `dteach identify`); empty = the URDF's. Any
  /// subset of the moving links, each at most once.
  std::vector<LinkInertial> links;
  /// Optional load on the flange (`model.payload`); the dynamics (RecursiveDynamics) add it to
  /// the last moving link. Absent = none.
  std::optional<Payload> payload;
  /// ConfigError naming joint, field, value and constraint (B > 0, K > 0, D >= 0, limits ordered,
  /// dq_max > 0, tau_max > 0, noise >= 0, phi2 > 0 when phi1 != 0); for links: name non-empty and
  /// unique, mass > 0, finite CoM, inertia symmetric and physically consistent.
  void validate() const;
};

/// Friction torque of one joint at velocity `v` [rad/s] -> [Nm] (the whole curve, both sides).
[[nodiscard]] double friction(const JointCalibration& j, double v) noexcept;
/// Its link-side part at the link velocity dq [rad/s]: friction_link_share * friction(j, dq) [Nm],
/// the part the joint torque sensor sees (tau_J = link dynamics + this - tau_ext).
[[nodiscard]] double link_friction(const JointCalibration& j, double dq) noexcept;
/// Its motor-side part at the motor velocity dtheta [rad/s]: (1 - friction_link_share) *
/// friction(j, dtheta) [Nm], behind the sensor (tau_m - tau_J = B ddtheta + this).
[[nodiscard]] double motor_friction(const JointCalibration& j, double dtheta) noexcept;

/// Reads the `model:` section of a calibration YAML (InputError naming file and key).
[[nodiscard]] Calibration load_calibration(const std::filesystem::path& file);
[[nodiscard]] Calibration parse_calibration(const std::string& yaml_text,
                                            const std::string& origin);
[[nodiscard]] std::string to_yaml(const Calibration& c);

/// A serial chain from a base link to a tip link, with its calibration.
class RobotModel {
 public:
  /// Builds the chain base_link -> tip_link of the URDF (revolute joints become KDL RotAxis
  /// joints; fixed joints are merged into segments). The calibration must name the chain's
  /// movable joints in order. InputError / ConfigError with the origin on failure.
  static RobotModel from_urdf(const std::string& urdf_xml, const std::string& base_link,
                              const std::string& tip_link, Calibration calibration,
                              const std::string& origin = "urdf");
  static RobotModel from_files(const std::filesystem::path& urdf,
                               const std::filesystem::path& calibration,
                               const std::string& base_link, const std::string& tip_link);
  /// The embedded default: Franka Emika Panda (calibration/panda.urdf + calibration/panda.yaml,
  /// Gaz et al. 2019 inertial and friction parameters), compiled into the library.
  static RobotModel panda();

  /// The same chain with another calibration (joint parameters and link inertial overrides; a
  /// link not listed in `calibration.links` gets the URDF's inertia back). Checked like
  /// from_urdf (names, order, link names): ConfigError / InputError with `origin`.
  [[nodiscard]] RobotModel with_calibration(Calibration calibration,
                                            const std::string& origin = "calibration") const;
  /// Inertial parameters of moving link i (0..dof-1) as the dynamics use them: mass [kg], CoM
  /// [m] and inertia about the CoM [kg m^2] in the link frame (merged fixed links included).
  /// The payload (calibration().payload) is not part of it: RecursiveDynamics adds it.
  [[nodiscard]] LinkInertial link_inertial(int link) const;
  /// Pose of the flange (the chain's tip link frame) in the frame of the last moving link: the
  /// fixed joints after the last movable one (the Panda: panda_link8 at (0, 0, 0.107) in
  /// panda_link7, no rotation); identity when the tip link is itself the last moving link.
  [[nodiscard]] Eigen::Isometry3d flange() const;

  RobotModel(RobotModel&&) noexcept;
  RobotModel& operator=(RobotModel&&) noexcept;
  ~RobotModel();
  /// An identical, independent model. KDL's Joint::pose() caches its last pose in mutable
  /// members, so one model's chain must not be used by two threads at once: each thread that
  /// computes with a shared model takes its own clone.
  [[nodiscard]] RobotModel clone() const;

  [[nodiscard]] int dof() const noexcept;
  [[nodiscard]] const Calibration& calibration() const noexcept;
  /// Names of the chain's links that carry a moving frame, base first; link i moves with joint i.
  [[nodiscard]] const std::vector<std::string>& link_names() const noexcept;
  /// Index into link_names(), or ConfigError naming the link and the known ones.
  [[nodiscard]] int link_index(const std::string& link) const;
  /// Gravity in the base frame [m/s^2]; default (0, 0, -9.81).
  [[nodiscard]] const Eigen::Vector3d& gravity() const noexcept;
  [[nodiscard]] const KDL::Chain& chain() const noexcept;

 private:
  RobotModel();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace dteach::model
