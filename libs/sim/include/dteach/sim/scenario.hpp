#pragma once
/// Scripted closed-loop scenarios: a YAML timeline of controller modes, set-point moves and
/// physical interactions (interactions.hpp) run on the simulated robot (closed_loop.hpp),
/// producing one labelled joint log (t, q, dq, tau_J measured, tau_ext from the momentum
/// observer, tau_ext_true, state). Format and semantics: docs/simulator.md, "Scenarios".
///
/// Reproducibility: every random draw comes from Rng::stream(seed, entry index, purpose), the
/// sensor noise from Rng::stream(seed, 0, sensor), and the simulation is a fixed sequence of
/// floating-point operations, so a scenario and a seed give bit-identical logs (and, through the
/// byte-reproducible HDF5 writer, files) run to run on a given build and libm. Output for a given
/// scenario changes only together with kScenarioVersion.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/controller/controller.hpp"
#include "dteach/log/log.hpp"
#include "dteach/sim/closed_loop.hpp"
#include "dteach/sim/interactions.hpp"
#include "dteach/sim/realism.hpp"
#include "dteach/sim/signals.hpp"

namespace dteach::sim {

inline constexpr std::string_view kScenarioGenerator = "dteach-sim-scenario";
inline constexpr int kScenarioVersion = 3;  // 2: shared-terms observer, encoders, end stops;
                                            // 3: own recursive dynamics (round-off vs KDL)

/// A number that is either fixed (lo == hi) or drawn uniformly from [lo, hi] once per run.
/// YAML: `0.2` or `[0.1, 0.3]`.
using Draw = Range;

/// Where an interaction touches the arm.
struct Attachment {
  std::string link;                                 ///< link name (RobotModel::link_names())
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  ///< [m], link frame
};

enum class EntryKind : std::uint8_t {
  mode,        ///< scripted controller mode from `at` on
  move,        ///< position set point: minimum-jerk joint move from the current set point
  tap,         ///< single tap
  double_tap,  ///< two taps
  push,        ///< push / squeeze (trapezoid)
  teaching,    ///< hand guiding the arm along a path, then stopping, holding and letting go
  release,     ///< hand holding the arm where it is, then letting go (grip release)
  obstacle,    ///< obstacle appearing (collision when a point penetrates it)
};
[[nodiscard]] std::string_view to_string(EntryKind k) noexcept;

/// One timeline entry. Fields not used by a kind keep their defaults (docs/simulator.md lists
/// which kind reads which key). Times are seconds from the scenario start.
struct Entry {
  EntryKind kind = EntryKind::mode;
  Draw at{0.0, 0.0};                      ///< start [s]
  controller::Mode mode = controller::Mode::position;  ///< mode
  std::vector<double> q;                  ///< move: target [rad]
  Draw move_s{2.0, 2.0};                  ///< move: duration [s]
  Attachment where;                       ///< interactions (not mode / move / obstacle)
  Eigen::Vector3d direction = Eigen::Vector3d::UnitY();  ///< tap / push force direction (world)
  // Taps.
  Draw tap_s{0.015, 0.06};       ///< each half-sine's duration [s]
  Draw peak_n{20.0, 40.0};       ///< first tap's peak force [N]
  Draw interval_s{0.1, 0.3};     ///< double tap: peak-to-peak interval [s]
  Draw second_ratio{0.9, 1.1};   ///< double tap: second peak / first peak [-]
  Draw second_tap_s{0.0, 0.0};   ///< double tap: second duration [s]; 0 = same as the first
  // Push.
  Draw ramp_s{0.2, 0.2};         ///< push ramps [s]
  Draw plateau_s{1.0, 1.0};      ///< push plateau [s]
  double fluctuation = 0.05;     ///< push hand fluctuation [-]
  // Hand (teaching / release).
  std::vector<Eigen::Vector3d> waypoints;  ///< teaching: offsets from the gripped point [m]
  std::vector<Draw> segment_s;             ///< teaching: one duration per waypoint [s]
  std::vector<Reversal> reversals;         ///< teaching: times relative to `at` [s]
  Draw grip_s{0.3, 0.3};
  Draw hold_s{1.0, 1.0};
  Draw release_s{0.5, 0.5};
  double stiffness = 300.0;  ///< hand / obstacle stiffness [N/m]
  double damping = 30.0;     ///< hand / obstacle damping [N s/m]
  // Obstacle.
  ObstacleShape shape = ObstacleShape::plane;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();   ///< [m] world
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  ///< plane outward normal
  double radius = 0.05;     ///< sphere [m]
  double until = 1e300;     ///< obstacle removed at this time [s]
  std::vector<Attachment> touch;  ///< obstacle: the arm's points that can hit it
  std::string label;        ///< optional label kind override (e.g. a tap labelled `collision`)
};

/// A whole scenario (YAML file). Defaults are valid apart from the timeline.
struct Scenario {
  std::string name = "scenario";  ///< parse_scenario: the `name:` key, else the origin's stem
  std::string description;
  std::uint64_t seed = 0;
  double duration_s = 10.0;   ///< [s]
  std::vector<double> initial_q = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};  ///< [rad]
  double physics_hz = 1000.0;  ///< integration rate [Hz] (a multiple of control_hz)
  double control_hz = 1000.0;  ///< controller / observer rate [Hz]
  double log_hz = 100.0;       ///< log rate [Hz] (divides control_hz)
  double torque_noise_scale = 1.0;  ///< multiplies the calibration's sensor noise [-]
  double encoder_resolution = 0.0;  ///< link encoder quantum of the measured q [rad]; 0 = exact
  double velocity_noise = 0.0;      ///< std. deviation of the measured dq's white noise [rad/s]
  bool joint_limits = true;         ///< end stops at the calibration's q_min / q_max
  double stop_stiffness = 2e4;      ///< end-stop stiffness [Nm/rad]
  double stop_damping_ratio = 1.0;  ///< end-stop damping ratio [-]
  std::vector<double> observer_gain;  ///< [1/s]; empty = estimator default
  /// Logged tau_ext estimator: momentum (default) or static_model (g - tau_J).
  estimator::Method estimator = estimator::Method::momentum;
  double inertia_scale = 1.0;  ///< the momentum observer's M and C are this x the true ones [-]
  /// Controller gains: empty = panda_sim_controller_params(); else a calibration YAML with a
  /// `controller:` section, as the file writes it (relative to the scenario file's directory).
  std::string controller_calibration;
  /// controller_calibration resolved by load_references() (empty: none).
  std::filesystem::path controller_path;
  /// The gains load_references() read from controller_path: Simulate() runs with these and reads
  /// no file (validate() refuses a controller_calibration that was not loaded).
  std::optional<controller::Params> controller_params;
  /// Realism (realism.hpp, docs/simulator.md "Realistic simulation"): `none`, `panda` or a
  /// profile file relative to the scenario's directory, as written under `realism:`.
  std::string realism = "none";
  /// The profile load_references() resolved (parse_scenario for none / panda); Simulate() draws
  /// this run's plant and offsets from it and the seed. Absent or disabled: the clean simulation.
  std::optional<RealismProfile> realism_profile;
  /// The profile file load_references() read for `realism` (an input of the run); empty for
  /// none / panda and when a command line's --realism replaced the key.
  std::filesystem::path realism_path;
  /// Per-joint scale for the label's receptor joint: argmax_j max_t |tau_true_j| / scale_j over
  /// the interaction (the recognizer's c1 of Table 2 by default).
  std::vector<double> receptor_scale = {8, 8, 4, 4, 2, 2, 1};
  double label_tail_s = 0.3;  ///< taps: the label extends this far after the last pulse [s]
  double pseudo_margin_s = 0.2;  ///< reversal labels: this far around the reversal [s]
  std::vector<Entry> timeline;

  /// ConfigError "scenario <name>: <field> = <value>: <constraint>".
  void validate(const model::RobotModel& model) const;
};

/// Reads a scenario from YAML text (docs/simulator.md) and reads no file: the files it names
/// (`controller:`) are only recorded, for load_references(). ConfigError naming `origin`, the key
/// path (e.g. `timeline[3].double_tap.interval_s`) and the problem; unknown keys are errors.
[[nodiscard]] Scenario parse_scenario(std::string_view yaml_text, std::string_view origin);
/// Resolves every file `s` names against `base_dir` (absolute names stay) and loads it into `s`
/// (controller_path, controller_params), so that Simulate() does no I/O. IoError / InputError
/// naming the file.
void load_references(Scenario& s, const std::filesystem::path& base_dir);
/// parse_scenario() of a file (IoError if unreadable), then load_references() against the file's
/// directory.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file);
/// load_scenario() with its `realism:` key replaced by `realism` (`name` as the key's text), e.g.
/// a command line's --realism: the file the key names is not looked up, so a scenario whose
/// profile file is missing still runs with another profile.
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& file, std::string name,
                                     RealismProfile realism);
/// The controller calibration file load_references() read for `s` (an input of the run), or
/// empty.
[[nodiscard]] std::filesystem::path controller_file(const Scenario& s);

/// Ground truth of one timeline entry after the draws and the run.
struct EntryTruth {
  EntryKind kind = EntryKind::mode;
  double t_start = 0.0;  ///< [s]
  double t_end = 0.0;    ///< [s] (obstacles: last contact, or t_start if none)
  int joint = 0;         ///< 1-based receptor joint (0: none)
  double peak_ratio = 0.0;  ///< max |tau_true_joint| / receptor_scale_joint [-]
  std::vector<TapPulse> pulses;       ///< taps
  double interval_s = 0.0;            ///< double tap: peak-to-peak [s]
  double second_ratio = 0.0;          ///< double tap [-]
  double contact_s = 0.0;             ///< obstacle: time in contact [s]
  double max_force_n = 0.0;           ///< obstacle: largest contact force [N]
  std::vector<log::Label> labels;
};

enum class ScenarioStatus : std::uint8_t { ok, unstable };
[[nodiscard]] std::string_view to_string(ScenarioStatus s) noexcept;

struct ScenarioSummary {
  ScenarioStatus status = ScenarioStatus::ok;
  std::string message;  ///< one line
  Scenario scenario;    ///< as run
  log::JointLog log;
  std::vector<EntryTruth> truth;  ///< parallel to scenario.timeline
  std::array<long long, log::kLabelKindCount> label_counts{};
  long long steps = 0;           ///< physics steps
  double wall_s = 0.0;           ///< not written to the log (it would break reproducibility)
  [[nodiscard]] bool ok() const noexcept { return status == ScenarioStatus::ok; }
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Commands the simulated robot in place of (or on top of) the scripted `mode:` / `move:`
/// entries: the behaviour state machines in closed loop (libs/sim/session.hpp). Simulate() calls
/// period() once per control period at t = k * control period, after the scripted entries and
/// the contacts of that period are applied and before ClosedLoop::step(), so the supervisor's
/// set_mode / set_setpoint / set_recorded_state win. It reads what a real robot's host would:
/// cl.arm() measured q, dq, tau_J_measured() and cl.tau_ext() (the observer's estimate of the
/// previous period); the true contact state is not its business.
class Supervisor {
 public:
  Supervisor() = default;
  Supervisor(const Supervisor&) = delete;
  Supervisor& operator=(const Supervisor&) = delete;
  virtual ~Supervisor() = default;
  /// Once, after the loop is reset at the initial pose and before the first period.
  virtual void begin(ClosedLoop& cl) = 0;
  /// Once per control period; must not throw and should not allocate.
  virtual void period(double t, ClosedLoop& cl) noexcept = 0;
};

/// Runs the scenario on `model` (its dof must match; the default Panda if null). Throws
/// ConfigError (validate()); a numerically exploding run (non-finite or |dq| > 100 rad/s) ends
/// early with status unstable.
[[nodiscard]] ScenarioSummary Simulate(const Scenario& scenario,  // NOLINT(readability-identifier-naming)
                                  const model::RobotModel* model = nullptr,
                                  Supervisor* supervisor = nullptr);

}  // namespace dteach::sim
