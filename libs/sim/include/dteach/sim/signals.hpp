#pragma once
/// Seeded signal-level generator of labelled joint logs for the double-tap recognizer.
///
/// Not a physical simulator: every event is a closed-form contact-torque waveform (half-sine
/// taps with a decaying structural resonance, trapezoid pushes, smooth teaching forces), placed
/// one after another with quiet gaps, so every label is unambiguous. In force-free stretches the
/// robot's joint velocity follows the human force through a first-order admittance per joint
/// (M dq/dt + D dq = tau_human: gravity compensation plus the damping loop of the paper's
/// Fig. 3); in locked stretches the robot holds still. The scenario mirrors Section III.C of Ren
/// et al.: the robot starts locked and every double tap toggles locked <-> force_free.
///
/// Reproducibility: every random draw comes from an Rng stream keyed only by
/// (options.seed, log index, purpose), and the distributions are implemented here from raw
/// 64-bit draws, so the draws are the same on every platform and standard library. The samples
/// additionally pass through std::sin/cos/exp/log/sqrt, which are deterministic run to run on a
/// given libm (a different libm may differ in the last bit). Output for given options changes
/// only together with kSignalsVersion.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/core/random.hpp"
#include "dteach/log/log.hpp"

namespace dteach::sim {

inline constexpr std::string_view kSignalsGenerator = "dteach-sim-signals";
/// Bumped whenever the same options can produce different samples or labels.
inline constexpr int kSignalsVersion = 1;

/// How many events of one kind a log gets: `count` when >= 0, otherwise
/// round(per_minute * duration_s / 60).
struct EventRate {
  double per_minute = 0.0;  ///< [1/min]
  int count = -1;           ///< exact count per log; -1 = use per_minute
  friend bool operator==(const EventRate&, const EventRate&) = default;
};

struct EventMix {
  EventRate double_tap{3.0};         ///< alternate locked / force_free (each one toggles the state)
  EventRate single_tap{2.0};         ///< in a random stretch, locked or force_free
  EventRate pseudo_double_tap{1.0};  ///< force_free only
  EventRate push{1.5};               ///< locked only
  EventRate teaching{1.5};           ///< force_free only
  /// Two taps closer than the recognizer's t1 (TapOptions::fast_interval), in a random stretch:
  /// a negative, labelled pseudo_double_tap (it must not toggle; the state does not change).
  EventRate fast_double_tap{0.0};
  friend bool operator==(const EventMix&, const EventMix&) = default;
};

/// Events per log, as derived from an EventMix and the duration.
struct EventCounts {
  int double_tap = 0;
  int single_tap = 0;
  int pseudo_double_tap = 0;
  int push = 0;
  int teaching = 0;
  int fast_double_tap = 0;
  [[nodiscard]] int total() const noexcept {
    return double_tap + single_tap + pseudo_double_tap + push + teaching + fast_double_tap;
  }
  friend bool operator==(const EventCounts&, const EventCounts&) = default;
};

/// Taps (single and double). A tap is a half-sine contact torque on every joint, scaled per joint
/// by joint_scale and a random gain vector whose largest entry (+-1) is on the receptor joint, so
/// the receptor is the joint with the largest peak / joint_scale, as the paper defines it. Each
/// tap is followed by a decaying resonance of one structural mode with the same projection.
struct TapOptions {
  Range duration_s{0.015, 0.06};   ///< length of each half-sine [s]
  Range peak_ratio{1.5, 4.0};      ///< first tap peak on the receptor / its joint_scale [-]
  IntervalDistribution interval;   ///< peak-to-peak time of the two taps of a double tap [s]
  Range second_ratio{0.6, 1.1};    ///< second tap peak / first tap peak [-]
  Range resonance_hz{8.0, 25.0};   ///< natural frequency of the mode [Hz]
  Range damping_ratio{0.05, 0.2};  ///< of the mode [-]
  /// Resonance amplitude / tap peak [-]: the resonance is -rebound * A * exp(-sigma t) *
  /// sin(omega_d t) from the end of the tap, so its first rebound may exceed c1.
  Range rebound{0.2, 0.8};
  double cross_gain_max = 0.8;  ///< non-receptor gains are uniform on [-this, this), < 1 [-]
  /// The resonance (and the label) ends where its envelope falls to this fraction [-]; the last
  /// part is faded to exactly zero so nothing leaks out of the label.
  double tail_cutoff = 0.005;
  /// Peak-to-peak time of a fast double tap's two taps [s]: lo >= duration_s.hi (no overlap) and
  /// hi <= interval.range.lo. Keep hi two samples under the recognizer's t1: peaks are only
  /// seen on the sample grid, so 0.08 s at 100 Hz can look like 0.09 s, never like t1 = 0.1 s.
  Range fast_interval{0.06, 0.08};
  /// Draw resonance_hz and damping_ratio once per log (one robot and transmission per log, its
  /// own RNG stream) instead of once per tap event (pose-dependent); rebound stays per event.
  bool resonance_per_log = false;
  friend bool operator==(const TapOptions&, const TapOptions&) = default;
};

/// Before a force-free tap the human brings the robot to rest: a short teaching motion whose
/// force decays to zero, then a still period (the paper's zero-speed / zero-force preamble).
struct StopOptions {
  Range force_nm{1.0, 10.0};  ///< teaching force on a joint of the largest joint_scale [Nm]
  Range ramp_s{0.3, 0.6};     ///< force ramp-up [s]
  Range cruise_s{0.3, 1.0};   ///< moving at constant force [s]
  Range stop_s{0.4, 1.0};     ///< force decaying to zero (the human stopping) [s]
  Range settle_s{0.3, 0.8};   ///< still, force released, before the first tap [s]
  friend bool operator==(const StopOptions&, const StopOptions&) = default;
};

/// Pushes / squeezes (locked only): a trapezoid with linear ramps and a slow fluctuation.
struct PushOptions {
  Range ramp_s{0.1, 0.5};      ///< each ramp [s]
  Range plateau_s{0.3, 2.0};   ///< [s]
  Range peak_ratio{1.0, 3.0};  ///< plateau on the principal joint / its joint_scale [-]
  double fluctuation = 0.08;   ///< peak relative fluctuation of the hand force, in [0, 0.5) [-]
  friend bool operator==(const PushOptions&, const PushOptions&) = default;
};

/// Teaching segments (force_free only): a slowly varying force and the motion it causes.
struct TeachingOptions {
  Range duration_s{2.0, 6.0};      ///< force duration [s]
  Range force_nm{1.0, 10.0};       ///< amplitude on a joint of the largest joint_scale [Nm]
  Range ramp_s{0.3, 0.8};          ///< ramp-up and ramp-down [s]
  Range modulation_hz{0.05, 0.5};  ///< frequency of the slowly turning force direction [Hz]
  friend bool operator==(const TeachingOptions&, const TeachingOptions&) = default;
};

/// Pseudo double taps (force_free only, Fig. 8 arrows 1 and 3): while the human moves the robot,
/// a quick reversal on one joint gives two humps of opposite sign, so |tau_ext| is bimodal with
/// peaks like a double tap; only the zero-speed / zero-force preconditions can reject it.
/// Labelled teaching (lead-in) | pseudo_double_tap (the reversal +- 0.2 s) | teaching (lead-out).
struct PseudoOptions {
  Range force_nm{4.0, 10.0};          ///< cruise teaching force, as TeachingOptions::force_nm [Nm]
  Range ramp_s{0.3, 0.6};             ///< ramp-up and ramp-down [s]
  Range cruise_s{0.6, 1.5};           ///< moving before and after the reversal [s]; lo >= 0.4
  Range hump_duration_s{0.06, 0.12};  ///< each half-sine hump [s]
  Range interval_s{0.12, 0.28};       ///< hump peak-to-peak [s]
  Range peak_ratio{1.5, 3.0};         ///< first hump on the receptor / its joint_scale [-]
  Range second_ratio{0.85, 1.15};     ///< second hump / first hump [-]
  /// The draw is repeated until the integral of ||dq|| over every 0.1 s window (the paper's s)
  /// inside the pseudo_double_tap label is at least this [deg].
  double min_motion_deg = 1.0;
  friend bool operator==(const PseudoOptions&, const PseudoOptions&) = default;
};

/// Force-free admittance and the initial pose. q is the integral of the true dq; so that it stays
/// plausible over many teaching events, teaching directions of a joint that strayed more than
/// 0.5 rad from home_pose point back towards it (as a human keeps the arm in its workspace).
struct MotionOptions {
  /// Joint damping per Nm of joint_scale [Nm s/rad per Nm]: D_j = this * joint_scale_j, so a
  /// teaching force moves every joint at similar speed (10 Nm on an 8 Nm joint: 0.5 rad/s).
  double damping_per_scale = 2.5;
  double time_constant_s = 0.15;  ///< M_j / D_j [s]
  /// Centre of the initial pose [rad]: dof entries, one (all joints) or none (zeros).
  std::vector<double> home_pose = {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785};
  double pose_spread_rad = 0.3;  ///< initial pose = home_pose + uniform(-this, this) [rad]
  friend bool operator==(const MotionOptions&, const MotionOptions&) = default;
};

/// White Gaussian sensor noise, added after all events (own RNG streams, so changing it does not
/// change the events).
struct NoiseOptions {
  /// tau_ext noise standard deviation per joint [Nm]: dof entries or one (all joints).
  std::vector<double> tau_std = {0.03, 0.03, 0.02, 0.02, 0.015, 0.015, 0.01};
  double dq_std = 0.001;  ///< joint velocity noise standard deviation [rad/s]
  friend bool operator==(const NoiseOptions&, const NoiseOptions&) = default;
};

/// Everything GenerateSignals() needs. Defaults are valid: 120 s logs at 100 Hz of a 7-joint arm whose
/// joint_scale is the paper's Table 2 c1.
struct SignalOptions {
  std::uint64_t seed = 0;     ///< the only source of randomness
  int logs = 1;               ///< number of logs
  double duration_s = 120.0;  ///< nominal length of each log [s]
  double rate_hz = 100.0;     ///< nominal sample rate [Hz]
  /// Timestamp jitter in [0, 0.9] [-]: sample k is at (k + jitter * u_k) / rate_hz with u_k
  /// uniform on [0, 1), so every dt is within +-jitter of 1 / rate_hz and t never drifts.
  double jitter = 0.0;
  int dof = 7;
  /// Per-joint torque scale [Nm] (c1-like): tap, push and pseudo amplitudes are multiples of it.
  std::vector<double> joint_scale = {8, 8, 4, 4, 2, 2, 1};
  double lead_in_s = 1.0;           ///< minimum quiet time before the first event [s], >= 1/rate_hz
  double min_gap_s = 0.5;           ///< minimum quiet time between events and after the last [s]
  bool write_tau_ext_true = false;  ///< also write the noiseless tau_ext as tau_ext_true
  EventMix events;
  TapOptions tap;
  StopOptions stop;
  PushOptions push;
  TeachingOptions teaching;
  PseudoOptions pseudo;
  MotionOptions motion;
  NoiseOptions noise;

  /// ConfigError naming the field (as its YAML key), its value and the violated constraint.
  /// Also checks that the worst case of every event fits into duration_s, so GenerateSignals() can always
  /// place them.
  void validate() const;
  /// Events per log (does not validate).
  [[nodiscard]] EventCounts counts() const;
  /// Number of samples per log: floor(duration_s * rate_hz) + 1.
  [[nodiscard]] log::Index samples_per_log() const;
  friend bool operator==(const SignalOptions&, const SignalOptions&) = default;
};

/// Reads options from YAML text on top of `base`. Keys are the field names, nested as maps
/// (`tap: {duration_s: [0.015, 0.06]}`) or dotted (`tap.duration_s: ...`); a Range is [lo, hi],
/// a per-joint list is a sequence or a single number, an IntervalShape is uniform|normal.
/// ConfigError names `origin`, the key and the problem (unknown keys are errors). Does not
/// validate().
[[nodiscard]] SignalOptions options_from_yaml(std::string_view text, const SignalOptions& base = {},
                                              std::string_view origin = "config");
/// Same from a file (IoError if unreadable).
[[nodiscard]] SignalOptions load_options(const std::filesystem::path& file,
                                         const SignalOptions& base = {});
/// YAML for `options` that options_from_yaml reads back exactly: block style, or one line in flow
/// style (used in log metadata). Options added after v1's metadata was fixed (fast double taps,
/// resonance_per_log) are left out while they have their defaults, so the metadata of logs
/// generated with the defaults keeps its bytes; read back on the default base they are restored.
[[nodiscard]] std::string to_yaml(const SignalOptions& options, bool flow = false);

enum class SignalStatus : std::uint8_t {
  ok,
  /// An event's constraints could not be met with the given ranges (e.g. a pseudo double tap
  /// too slow for PseudoOptions::min_motion_deg): message says which; logs are empty.
  infeasible,
};
[[nodiscard]] std::string_view to_string(SignalStatus s) noexcept;

/// A half-sine pulse: a tap, or a hump of a pseudo double tap.
struct Pulse {
  double t_start = 0.0;    ///< [s]
  double t_peak = 0.0;     ///< [s]
  double duration = 0.0;   ///< [s]
  double amplitude = 0.0;  ///< signed peak on the receptor joint [Nm]
};

/// Ground truth of one generated event, in the log's clock. Fields not listed for a kind are 0.
struct EventTruth {
  log::LabelKind kind = log::LabelKind::noise;  ///< the event's main label kind
  log::BehaviorState state = log::BehaviorState::locked;
  int joint = 0;         ///< 1-based receptor (taps, pseudo) / principal (push) joint; 0 teaching
  double t_start = 0.0;  ///< episode start [s]: its noiseless signals are zero outside
  double t_end = 0.0;    ///< episode end [s] (includes a force-free robot coming to rest)
  std::vector<log::Label> labels;  ///< labels of this event, in time order
  /// Per-joint projection [-] (taps, pushes, pseudo humps): receptor entry +-1, others smaller.
  std::vector<double> gains;
  std::vector<Pulse> pulses;     ///< taps (1 or 2), pseudo humps (2)
  double interval_s = 0.0;       ///< pulse 2 peak - pulse 1 peak [s] (double tap, pseudo)
  double amplitude_ratio = 0.0;  ///< |pulse 2| / |pulse 1| [-] (double tap, pseudo)
  double resonance_hz = 0.0;     ///< natural frequency [Hz] (taps)
  double damping_ratio = 0.0;    ///< [-] (taps)
  double rebound = 0.0;          ///< resonance amplitude / tap amplitude [-] (taps)
  double force_nm = 0.0;     ///< teaching / preamble / cruise force, or push plateau on joint [Nm]
  double ramp_up_s = 0.0;    ///< (push, teaching, pseudo, force-free taps' preamble)
  double plateau_s = 0.0;    ///< push plateau, teaching duration, preamble cruise [s]
  double ramp_down_s = 0.0;  ///< (push, teaching, pseudo, force-free taps' preamble)
  double settle_s = 0.0;     ///< force-free taps: still time before the first tap [s]
  double min_motion_deg = 0.0;  ///< pseudo: smallest 0.1 s integral of ||dq|| in its label
  int attempts = 0;             ///< draws needed (pseudo may redraw; others 1)
  /// Two taps closer than t1 (EventMix::fast_double_tap; kind pseudo_double_tap): the tap fields
  /// (pulses, interval_s, amplitude_ratio, resonance) are set as for a double tap.
  bool fast_taps = false;
};

struct LogTruth {
  std::vector<double> q0;  ///< initial pose [rad]
  EventCounts counts;
  std::vector<EventTruth> events;  ///< in time order
};

/// Outcome of GenerateSignals(), in the manner of Ceres' Solver::Summary.
struct SignalSummary {
  SignalStatus status = SignalStatus::ok;
  std::string message;    ///< one line: what was generated, or why not
  SignalOptions options;  ///< as used
  std::vector<log::JointLog> logs;
  std::vector<LogTruth> truth;                                 ///< parallel to logs
  std::array<long long, log::kLabelKindCount> label_counts{};  ///< over all logs

  [[nodiscard]] bool ok() const noexcept { return status == SignalStatus::ok; }
  /// A few lines: generator, seed, sizes, label counts per kind.
  [[nodiscard]] std::string brief_report() const;
  /// brief_report() plus every log and every event with its drawn parameters.
  [[nodiscard]] std::string full_report() const;
};

/// Generates options.logs labelled logs. Throws ConfigError (options.validate()); everything
/// else is reported in the SignalSummary. The samples, labels and truth of log i depend only on the
/// options and i, not on options.logs (only the metadata names the log count).
// Capitalised like Ceres' Solve(): the interface this generator was specified with.
[[nodiscard]] SignalSummary GenerateSignals(const SignalOptions& options);  // NOLINT(readability-identifier-naming)

}  // namespace dteach::sim
