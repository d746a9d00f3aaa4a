#pragma once
/// Physical interactions between a human (or the environment) and the simulated arm. Each one
/// is a force at a point of a link, in world (base-frame) directions, given as a ForceLaw that
/// the arm evaluates at every step (docs/simulator.md, "Interactions"):
///
///   tap         half-sine pulses F(t) = F_i sin(pi (t - t_i) / T_i) along a direction: one
///               (single tap) or two (double tap, interval = peak-to-peak time)
///   push        trapezoid (linear ramps, plateau) with an optional slow hand fluctuation
///               (push or squeeze)
///   hand        a human hand coupled to a moving target by a spring-damper
///               F = grip(t) [k (x_target - x) + d (v_target - v)]: teaching guidance along a
///               smooth path (minimum-jerk segments through waypoints, optional quick reversals:
///               the bimodal pseudo double tap of the paper's Fig. 8), a human stopping (the
///               path ends, the hand holds), and grip release (grip ramps to 0)
///   obstacle    a spring-damper contact with a plane or a sphere that appears at a time: the
///               force F = max(0, k depth + c d(depth)/dt) n acts while the point penetrates
///
/// All laws are pure functions of (t, x, v) once begun (hand: begin() fixes the path's origin at
/// the point's position), noexcept and allocation-free.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "dteach/sim/arm.hpp"

namespace dteach::sim {

/// A half-sine pulse of a tap [s], [N].
struct TapPulse {
  double t_start = 0.0;   ///< [s]
  double duration = 0.0;  ///< [s], > 0
  double peak = 0.0;      ///< [N], >= 0
  [[nodiscard]] double t_peak() const noexcept { return t_start + 0.5 * duration; }
  [[nodiscard]] double t_end() const noexcept { return t_start + duration; }
};

/// One or two half-sine pulses along a fixed unit direction.
class TapLaw final : public ForceLaw {
 public:
  TapLaw(std::vector<TapPulse> pulses, const Eigen::Vector3d& direction);
  [[nodiscard]] Eigen::Vector3d force(double t, const Eigen::Vector3d& x,
                                      const Eigen::Vector3d& v) const noexcept override;
  [[nodiscard]] bool state_dependent() const noexcept override { return false; }
  [[nodiscard]] const std::vector<TapPulse>& pulses() const noexcept { return pulses_; }

 private:
  std::vector<TapPulse> pulses_;
  Eigen::Vector3d dir_;
};

/// Trapezoid: 0 -> peak over ramp_up, held for plateau, -> 0 over ramp_down, times
/// (1 + fluctuation sin(2 pi f (t - t_start) + phase)) on the plateau and ramps.
struct PushProfile {
  double t_start = 0.0;      ///< [s]
  double ramp_up = 0.2;      ///< [s], >= 0
  double plateau = 1.0;      ///< [s], >= 0
  double ramp_down = 0.2;    ///< [s], >= 0
  double peak = 10.0;        ///< [N], >= 0
  double fluctuation = 0.0;  ///< relative amplitude of the hand's fluctuation [-], in [0, 0.5)
  double fluctuation_hz = 2.0;  ///< [Hz]
  double phase = 0.0;           ///< [rad]
  [[nodiscard]] double t_end() const noexcept { return t_start + ramp_up + plateau + ramp_down; }
  [[nodiscard]] double value(double t) const noexcept;  ///< [N]
};

class PushLaw final : public ForceLaw {
 public:
  PushLaw(PushProfile profile, const Eigen::Vector3d& direction);
  [[nodiscard]] Eigen::Vector3d force(double t, const Eigen::Vector3d& x,
                                      const Eigen::Vector3d& v) const noexcept override;
  [[nodiscard]] bool state_dependent() const noexcept override { return false; }
  [[nodiscard]] const PushProfile& profile() const noexcept { return p_; }

 private:
  PushProfile p_;
  Eigen::Vector3d dir_;
};

/// A quick back-and-forth of the hand's target while it moves (Fig. 8, arrows 1 and 3): the
/// target is displaced by -amplitude * b((t - t_start) / duration) along the path's direction at
/// t_start, with the smooth bump b(s) = sin^2(pi s) on [0, 1] (0 outside): it brakes, goes back
/// and catches up, which makes the contact force bimodal.
struct Reversal {
  double t_start = 0.0;      ///< [s]
  double duration = 0.25;    ///< [s], > 0
  double amplitude = 0.03;   ///< [m], >= 0
  [[nodiscard]] double t_end() const noexcept { return t_start + duration; }
};

/// The hand's plan. Times are absolute [s]; positions are offsets [m] from the point's position
/// when the hand grips (begin()).
struct HandPlan {
  double t_grip = 0.0;   ///< grip starts closing [s]
  double grip_s = 0.3;   ///< grip ramp 0 -> 1 [s], > 0
  double t_move = 0.3;   ///< first path segment starts [s], >= t_grip
  /// Waypoints (offsets from the start [m]); segment i goes from waypoint i-1 (the start for
  /// i = 0) to waypoint i in segment_s[i] seconds with a minimum-jerk profile.
  std::vector<Eigen::Vector3d> waypoints;
  std::vector<double> segment_s;
  std::vector<Reversal> reversals;
  double hold_s = 1.0;     ///< holding still at the last waypoint (the human stopped) [s], >= 0
  double release_s = 0.5;  ///< grip ramp 1 -> 0 [s], > 0
  double stiffness = 300.0;  ///< k [N/m], > 0
  double damping = 30.0;     ///< d [N s/m], >= 0
  [[nodiscard]] double t_stop() const noexcept;     ///< end of the path [s]
  [[nodiscard]] double t_release() const noexcept;  ///< release starts [s]
  [[nodiscard]] double t_end() const noexcept;      ///< grip fully open [s]
};

class HandLaw final : public ForceLaw {
 public:
  explicit HandLaw(HandPlan plan);
  /// Fixes the path's origin (the gripped point's world position [m]); before it the force is 0.
  void begin(const Eigen::Vector3d& x0) noexcept;
  [[nodiscard]] bool begun() const noexcept { return begun_; }
  [[nodiscard]] Eigen::Vector3d force(double t, const Eigen::Vector3d& x,
                                      const Eigen::Vector3d& v) const noexcept override;
  /// Target position [m] and velocity [m/s] at t (origin + path + reversals).
  void target(double t, Eigen::Vector3d& x, Eigen::Vector3d& v) const noexcept;
  [[nodiscard]] double grip(double t) const noexcept;  ///< [0, 1]
  [[nodiscard]] const HandPlan& plan() const noexcept { return plan_; }

 private:
  HandPlan plan_;
  std::vector<double> seg_start_;          // absolute start time of each segment [s]
  std::vector<Eigen::Vector3d> rev_dir_;   // unit path direction at each reversal
  Eigen::Vector3d x0_ = Eigen::Vector3d::Zero();
  bool begun_ = false;
};

enum class ObstacleShape : std::uint8_t { plane, sphere };

/// A rigid obstacle touched through a spring-damper (Hunt-Crossley-like, never pulling).
struct ObstacleSpec {
  ObstacleShape shape = ObstacleShape::plane;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< plane point / sphere centre [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< plane: outward unit normal
  double radius = 0.05;        ///< sphere radius [m], > 0
  double stiffness = 2e4;      ///< [N/m], > 0
  double damping = 200.0;      ///< [N s/m], >= 0
  double t_appear = 0.0;       ///< [s]
  double t_vanish = 1e300;     ///< [s]
  /// Penetration depth [m] (> 0 inside) and the outward normal at x.
  [[nodiscard]] double depth(const Eigen::Vector3d& x, Eigen::Vector3d& n) const noexcept;
};

class ObstacleLaw final : public ForceLaw {
 public:
  explicit ObstacleLaw(ObstacleSpec spec);
  [[nodiscard]] Eigen::Vector3d force(double t, const Eigen::Vector3d& x,
                                      const Eigen::Vector3d& v) const noexcept override;
  [[nodiscard]] const ObstacleSpec& spec() const noexcept { return s_; }

 private:
  ObstacleSpec s_;
};

/// Minimum-jerk interpolation s(u) = 10 u^3 - 15 u^4 + 6 u^5 on [0, 1] and its derivative
/// ds/du (clamped outside).
[[nodiscard]] double minimum_jerk(double u) noexcept;
[[nodiscard]] double minimum_jerk_rate(double u) noexcept;

}  // namespace dteach::sim
