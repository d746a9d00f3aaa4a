#pragma once
/// Realistic simulation (docs/simulator.md, "Realistic simulation"): what makes a real robot's
/// contact-torque estimate differ from the clean simulator's.
///
///  - Model error: the simulated plant is the observer's model with per-link inertial errors
///    (mass, CoM and inertia scales), an unmodelled payload on the flange and friction scaled per
///    joint. The observer, the controller's friction compensation and every tool keep the
///    nominal model, so tau_ext carries model error in motion and the joints' ringing after a tap.
///  - Sensor: a per-joint offset of the torque reading the estimator sees (0.3-0.9 Nm, as a real
///    tau_ext_hat_filtered at rest) with a slow linear drift; encoder quantization and dq noise.
///  - Estimate: the momentum observer on the nominal model evaluated at the measured samples,
///    then a first-order low-pass, as libfranka's filtered estimate.
///
/// A RealismProfile gives ranges (calibration/realism/*.yaml, compiled in as `panda`); each run
/// draws one Realism from substreams of its seed (draw_realism), so the same seed gives the same
/// robot, bit for bit, whatever else runs in parallel.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/random.hpp"
#include "dteach/core/types.hpp"
#include "dteach/model/model.hpp"
#include "dteach/model/recursive.hpp"

namespace dteach::sim {

/// Ranges of a realism profile. Every field at its default means "no such effect"; a profile
/// with every field at its default is `none`.
struct RealismProfile {
  std::string name = "none";  ///< "none", "panda", or the file it was read from
  // Model error (plant vs the observer's model).
  double link_mass = 0.0;     ///< relative half-width of each link's mass scale [-], in [0, 0.5]
  double link_com = 0.0;      ///< same for each link's centre of mass [-], in [0, 0.5]
  double link_inertia = 0.0;  ///< same for each link's inertia about its CoM [-], in [0, 0.5]
  Range payload_mass{0.0, 0.0};   ///< unmodelled flange load [kg], 0 <= lo <= hi <= 5
  Range payload_com{0.0, 0.0};    ///< its CoM along the flange z axis [m], |.| <= 0.5
  Range friction_scale{1.0, 1.0};  ///< plant friction / model friction per joint [-], in (0, 3]
  // Sensor.
  Range offset{0.0, 0.0};  ///< |tau_ext offset| per joint, random sign [Nm], 0 <= lo <= hi <= 10
  double drift = 0.0;      ///< largest |offset drift rate| per joint [Nm/s], in [0, 1]
  double encoder_resolution = 0.0;  ///< link encoder quantum [rad], >= 0 (0: exact)
  double velocity_noise = 0.0;      ///< dq white noise [rad/s], >= 0
  // Estimate.
  double gain = 0.0;       ///< momentum observer gain [1/s]; 0 = the scenario's / default
  double filter_hz = 0.0;  ///< first-order low-pass cut-off of the estimate [Hz]; 0 = none

  /// False for `none` (every effect off): the simulation is then exactly the clean one.
  [[nodiscard]] bool enabled() const noexcept;
  /// ConfigError "realism <field> = <value>: <rule>".
  void validate() const;
};

/// The shipped profile `panda` (calibration/realism/panda.yaml, compiled in).
[[nodiscard]] const RealismProfile& panda_realism();
/// The text of calibration/realism/panda.yaml as compiled in.
[[nodiscard]] const std::string& panda_realism_yaml();
/// A realism file: a top-level `realism:` map (docs/simulator.md). InputError naming the origin,
/// the key and what was expected; unknown keys are errors.
[[nodiscard]] RealismProfile parse_realism(std::string_view yaml_text, const std::string& origin);
/// `none`, `panda`, or a file (read with parse_realism, its name recorded). IoError / InputError.
[[nodiscard]] RealismProfile load_realism(const std::string& name_or_file);

/// One run's draw: the plant and the sensor's offsets.
struct Realism {
  RealismProfile profile;
  /// The simulated robot: the nominal model with the drawn link errors, payload and friction.
  std::shared_ptr<const model::RobotModel> plant;
  JointVector mass_scale, com_scale, inertia_scale;  ///< per link [-]
  model::Payload payload;   ///< the unmodelled load (mass 0: none)
  JointVector friction_scale;  ///< per joint [-]
  JointVector offset;  ///< tau_ext offset at t = 0 per joint [Nm] (the reading's is -offset)
  JointVector drift;   ///< its rate [Nm/s]
  /// One line for the log's `sim_realism` metadata: profile, seed-drawn payload, offsets.
  [[nodiscard]] std::string describe() const;
};

/// Draws a Realism for `nominal` from Rng::stream(seed, 0, 111..114) (model error, payload,
/// friction, offsets): deterministic in (profile, nominal, seed). ConfigError for a bad profile.
[[nodiscard]] std::shared_ptr<const Realism> draw_realism(const RealismProfile& profile,
                                                          const model::RobotModel& nominal,
                                                          std::uint64_t seed);

/// The per-period part, run by ClosedLoop when its options carry a Realism: the estimator's view
/// of the plant. Every call is noexcept and allocation-free after construction.
class RealisticSensing {
 public:
  /// `nominal` (the observer's model) must outlive this; period [s] is the control period.
  RealisticSensing(const model::RobotModel& nominal, std::shared_ptr<const Realism> realism,
                   double period);
  void reset() noexcept;
  /// The torque reading the estimator sees at time t [s]: tau_J - (offset + drift t) [Nm].
  const JointVector& sensed_tau_J(double t, const JointVector& tau_J) noexcept;
  /// The nominal model's M and C dq + g at the midpoint of the measured samples (q, dq) and the
  /// previous ones: the terms the observer integrates over the last period.
  void observer_terms(const JointVector& q, const JointVector& dq) noexcept;
  [[nodiscard]] const Eigen::MatrixXd& mass_mid() const noexcept { return m_; }
  [[nodiscard]] const JointVector& bias_mid() const noexcept { return b_; }
  /// The nominal model's g(q) [Nm] (the static estimate).
  const JointVector& gravity(const JointVector& q) noexcept;
  /// The first-order low-pass of the estimate (identity when filter_hz is 0) [Nm].
  const JointVector& filter(const JointVector& tau_ext) noexcept;
  [[nodiscard]] const Realism& realism() const noexcept { return *r_; }

 private:
  std::shared_ptr<const Realism> r_;
  model::RecursiveDynamics dyn_;
  double alpha_ = 1.0;
  bool started_ = false;
  JointVector tau_, q_prev_, dq_prev_, q_mid_, v_mid_, b_, g_, y_;
  Eigen::MatrixXd m_;
};

}  // namespace dteach::sim
