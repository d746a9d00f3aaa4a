#pragma once
/// The double-tap "pattern force" recognizer: Algorithm 1 (Table 1) of Ren, Dong, Wu, Chen,
/// "Design of Direct Teaching Behavior of Collaborative Robot Based on Force Interaction",
/// made exact for sampled data. Every choice the paper leaves open is in docs/recognizer.md.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dteach/core/types.hpp"

namespace dteach::recognizer {

/// How the second threshold c2 follows the first peak (docs/recognizer.md).
enum class C2Mode : std::uint8_t {
  constant,  ///< c2 = a p1: the paper's eq. (1)
  decay,     ///< c2(t) = p1 max(a_min, a exp(-(t - t_p1) / tau_r)): beyond the paper
};
[[nodiscard]] std::string_view to_string(C2Mode m) noexcept;

/// Recognizer thresholds (validated, then immutable inside a Recognizer).
/// Defaults are Table 2 of the paper (the DCRA robot).
struct Params {
  /// first-peak threshold per joint [Nm]; its size is the dof
  std::vector<double> c1 = {8, 8, 4, 4, 2, 2, 1};
  /// second-peak scale: c2_k = a * p1_k [-]; must exceed the resonance attenuation per period
  double a = 0.99;
  /// earliest tap interval t_v [s] (exclusive)
  double t1 = 0.1;
  /// latest tap interval t_v [s] (exclusive)
  double t2 = 0.3;
  /// length of the zero-speed / zero-force window [s]
  double s = 0.1;
  /// zero-speed threshold on the integral of ||dq|| over s [deg]
  double e_v = 0.5;
  /// zero-force threshold on the integral of ||tau_ext|| over s [Nm s]
  double e_f = 0.5;
  /// between the two taps |f_k| must fall below dip * c1_k [-], in (0, 1]: two peaks, not a plateau
  double dip = 1.0;
  /// second-threshold rule; constant is the paper's (a_min and tau_r are then unused)
  C2Mode c2_mode = C2Mode::constant;
  /// decay mode: floor of the second-peak scale, c2 >= a_min * p1 [-]; 0 < a_min <= a
  double a_min = 0.3;
  /// decay mode: time constant of the ringing envelope the scale follows [s]; > 0
  /// (decay_time_constant(): 2 B / D of the Panda's joints 1-4 is 0.078 s)
  double tau_r = 0.078;

  /// ConfigError naming the field, its value and the violated constraint.
  void validate() const;
  /// validate() plus c1.size() == dof.
  void validate(int dof) const;
  friend bool operator==(const Params&, const Params&) = default;
};

/// Envelope time constant of a flexible joint's ringing [s]: the motor inertia `inertia` B
/// [kg m^2] against a locked link through stiffness K [Nm/rad] and damping D [Nm s/rad],
/// B x'' + D x' + K x = 0, decays as exp(-zeta omega_n t) with zeta omega_n = D / (2 B): 2 B / D.
/// ConfigError unless B, K, D > 0 and the mode is underdamped (zeta = D / (2 sqrt(K B)) < 1).
[[nodiscard]] double decay_time_constant(double stiffness, double damping, double inertia);
/// The same from a measured ratio of successive ringing peaks (`dteach identify`'s attenuation
/// per period, in (0, 1)) and the ringing's period [s]: -period / ln(ratio). ConfigError otherwise.
[[nodiscard]] double decay_time_constant_from_attenuation(double ratio, double period);

/// Sets one parameter from text, as `--set key=value` does: keys c1 (comma list), a, t1, t2,
/// s, e_v, e_f, dip, c2_mode (constant or decay), a_min, tau_r. ConfigError for an unknown key,
/// a value that is not a finite number (spaces around it allowed) or an unknown c2_mode. Does
/// not validate().
void set_param(Params& params, std::string_view key, std::string_view value);
/// Parses "key=value" and calls set_param.
void set_param(Params& params, std::string_view assignment);

/// Why a candidate was not taken.
enum class Reason : std::uint8_t {
  none = 0,               ///< recognized
  moving,                 ///< zero-speed precondition failed (integral of ||dq|| >= e_v)
  loaded,                 ///< zero-force precondition failed (integral of ||tau_ext|| >= e_f)
  too_early,              ///< a second peak >= c2 came with t_v <= t1
  second_peak_too_small,  ///< second peaks came inside (t1, t2) but all below c2
  timeout,                ///< no second peak inside (t1, t2)
};
inline constexpr int kReasonCount = 6;
[[nodiscard]] std::string_view to_string(Reason r) noexcept;

/// The outcome of one candidate (a confirmed first peak over threshold). All times use the
/// log's clock.
struct Event {
  bool recognized = false;
  Reason reason = Reason::none;
  int joint = -1;          ///< receptor joint k, 0-based
  double t_start = 0.0;    ///< first sample of the first peak's excursion [s]
  double t_p1 = 0.0;       ///< time of the first peak [s]
  double p1 = 0.0;         ///< first peak |f_k| [Nm]
  double ratio = 0.0;      ///< p1 / c1_k [-]
  /// second threshold [Nm]: a * p1; in decay mode its value at the deciding second peak's t_v
  /// (at t_p1, a * p1, when there is none)
  double c2 = 0.0;
  double t_p2 = 0.0;       ///< time of the second peak [s]; NaN when none
  double p2 = 0.0;         ///< second peak |f_k| [Nm]; NaN when none
  double t_v = 0.0;        ///< t_p2 - t_p1 [s]; NaN when none
  double t_decided = 0.0;  ///< time of the sample at which the outcome was decided [s]
  double int_v = 0.0;      ///< integral of ||dq|| over the s-window before t_start [deg]
  double int_f = 0.0;      ///< integral of ||tau_ext|| over the s-window before t_start [Nm s]
};

/// One-line human-readable description with the numbers behind the outcome.
[[nodiscard]] std::string describe(const Event& e);

/// Internal phase of the recognizer.
enum class Phase : std::uint8_t {
  idle,         ///< waiting for any |f_i| > c1_i
  first_peak,   ///< inside the first excursion, waiting for the leader joint's peak to be confirmed
  wait_dip,     ///< p1 confirmed; waiting for |f_k| < dip * c1_k
  wait_second,  ///< dipped; waiting for the next excursion of |f_k| above c1_k
  second_peak,  ///< inside that excursion, waiting for its peak to be confirmed
  holdoff,      ///< outcome given; waiting for the signal (and, after recognition, preconditions)
};

/// Slack of the recognizer's time comparisons [s]: timestamps are rounded decimals (0.01 * k), so
/// window edges and the open interval (t1, t2) get it, and a nominal t_v of exactly t1 or t2 is
/// outside whatever the rounding (R2, R4). An interval stays in the s-window while the sample
/// before the current one is at most s + kTimeSlack after the interval's start.
inline constexpr double kTimeSlack = 1e-9;

/// Window integrals are kept in fixed point (units of 2^-40) so that adding and evicting a
/// sample cancel exactly: no drift over arbitrarily long logs, and a quiet window is exactly 0.
inline constexpr double kWindowQuantum = 0x1.0p-40;

/// Sliding-window entry: one sample interval's contribution to the s-window integrals.
struct WindowEntry {
  double t = 0.0;       ///< start of the interval [s]
  std::int64_t cv = 0;  ///< ||dq|| * dt [rad / kWindowQuantum]
  std::int64_t cf = 0;  ///< ||tau_ext|| * dt [Nm s / kWindowQuantum]
};

/// Plain state of a Recognizer: everything step() reads and writes besides the Params.
struct State {
  Phase phase = Phase::idle;
  bool have_prev = false;
  double t_prev = 0.0;  ///< previous sample time [s]
  // s-window over the samples before the current one (ring buffer, fixed capacity).
  std::vector<WindowEntry> window;  ///< capacity fixed at construction
  std::size_t head = 0;             ///< index of the oldest entry
  std::size_t count = 0;            ///< entries in use
  std::int64_t sum_v = 0;           ///< [rad / kWindowQuantum]
  std::int64_t sum_f = 0;           ///< [Nm s / kWindowQuantum]
  std::uint64_t window_merges = 0;  ///< samples merged because the window was full (rate > hint)
  std::size_t capped = 0;  ///< entries at the per-entry cap: their true integral is larger
  // First excursion.
  std::array<double, kMaxJoints> run_max{};  ///< per-joint max |f_i| during the first excursion
  std::array<double, kMaxJoints> run_max_t{};
  double excursion_int_v = 0.0;  ///< window integrals frozen at excursion start
  double excursion_int_f = 0.0;
  // Candidate.
  Event cand;
  double exc_max = 0.0;  ///< max |f_k| of the current second-peak excursion [Nm]; in wait_dip
                         ///< the current rise (0: none)
  double dip_low = 0.0;  ///< wait_dip: lowest |f_k| since the last peak [Nm]
  double exc_max_t = 0.0;
  double best_small_p2 = 0.0;  ///< largest sub-c2 second peak inside (t1, t2) [Nm]; 0 = none
  double best_small_t = 0.0;
  double best_small_c2 = 0.0;  ///< c2 at best_small_t [Nm] (decay mode: nearest its threshold)
  bool holdoff_needs_quiet = false;  ///< after recognition the preconditions must hold again
  double t_last_over = -1e300;       ///< last time any |f_i| exceeded c1_i [s]
  std::uint64_t samples = 0;
  std::uint64_t skipped = 0;  ///< non-finite or non-increasing samples ignored
};

/// One sample: time and per-joint values (dof entries each).
struct Sample {
  double t = 0.0;                   ///< [s]
  std::span<const double> dq;       ///< joint velocity [rad/s]
  std::span<const double> tau_ext;  ///< estimated contact torque [Nm]
};

/// Consecutive samples in memory: row i is t[i] and dof values each of dq and tau_ext, rows
/// stored one after the other (row-major, as log::SampleBlock keeps them).
struct Rows {
  std::span<const double> t;        ///< [s]
  std::span<const double> dq;       ///< t.size() * dof values [rad/s]
  std::span<const double> tau_ext;  ///< t.size() * dof values [Nm]
};

/// Streaming recognizer. step() is O(1), noexcept, allocation-free and uses only the samples'
/// own timestamps, so identical input gives bit-identical events whatever the block size.
class Recognizer {
 public:
  /// Validates `params` for `dof` (ConfigError). `min_dt_hint` [s] sizes the s-window buffer
  /// (samples closer than that are merged, never lost: see docs/recognizer.md). ConfigError too
  /// for a DTEACH_SIMD environment variable that is not sse2, avx2 or empty (docs/recognizer.md,
  /// "Block path").
  Recognizer(Params params, int dof, double min_dt_hint = 1e-4);

  /// Entries of the s-window buffer for samples at least `min_dt_hint` [s] apart.
  [[nodiscard]] static double window_entries(double s, double min_dt_hint) noexcept;

  /// Processes one sample; returns the outcome of a candidate when one is decided at it.
  std::optional<Event> step(const Sample& sample) noexcept;
  /// Same as step() on every row in order, appending each decided event to `events`: the
  /// events and the state afterwards are identical, the s-window's ring position aside. Rows that
  /// cannot change the phase are only scanned and the window is rebuilt when it is read
  /// (docs/recognizer.md, "Block path"). ConfigError when dq or tau_ext is shorter than t * dof.
  void step_block(const Rows& rows, std::vector<Event>& events);
  /// Back to the initial state (empty window, idle), keeping the allocation.
  void reset() noexcept;

  [[nodiscard]] const Params& params() const noexcept { return params_; }
  [[nodiscard]] const State& state() const noexcept { return state_; }
  [[nodiscard]] int dof() const noexcept { return dof_; }

 private:
  /// The joint counts with their own instance of the per-row code, loops unrolled (the arm sizes
  /// dteach models); any other count runs the same code with a run-time count.
  using Dof6 = std::integral_constant<std::size_t, 6>;
  using Dof7 = std::integral_constant<std::size_t, 7>;
  /// f(dof) with dof_ as a Dof6, a Dof7 or else a std::size_t.
  template <typename F>
  decltype(auto) with_dof(F&& f) const {
    switch (dof_) {
      case 6:
        return f(Dof6{});
      case 7:
        return f(Dof7{});
      default:
        return f(static_cast<std::size_t>(dof_));
    }
  }
  /// step() on row values (`dof` each: a with_dof() type); with kLive false the s-window is left
  /// alone (step_block rebuilds it before anything reads it). Returns the decided event or
  /// nullptr.
  template <bool kLive, typename Dof>
  const Event* step_impl(double t, const double* dq, const double* tau_ext, Dof dof) noexcept;
  /// The phase logic of step() for a valid sample; reads the window only in idle when over and
  /// in holdoff after a recognition.
  template <typename Dof>
  inline const Event* advance(double t, const std::array<double, kMaxJoints>& af, bool over,
                              Dof dof) noexcept;
  struct Pending;
  /// step_block's work for `dof` joints (a with_dof() type).
  template <typename Dof>
  void step_rows(const Rows& rows, std::vector<Event>& events, Dof dof);
  template <typename Dof>
  std::size_t scan(const Rows& rows, std::size_t i, Pending& pend, Dof dof) noexcept;
  /// scan() in first_peak and second_peak.
  template <typename Dof>
  std::size_t scan_peak(const Rows& rows, std::size_t i, Pending& pend, Dof dof) noexcept;
  /// Rows [first, end) scanned: the counters, t_prev and t_last_over they leave, and the
  /// pending window updates they add.
  void scanned(Pending& pend, std::size_t first, std::size_t end, double t_prev, double min_dt,
               double t_last_over) noexcept;
  /// The pending rows' s-window updates before row `end` (`dof`: a with_dof() type).
  template <typename Dof>
  void rebuild_window(const Rows& rows, const Pending& pend, std::size_t end, Dof dof) noexcept;
  /// push_window for rows [r, end), all accepted, with room for each entry (no merge), for `dof`
  /// joints (a with_dof() type).
  template <typename Dof>
  void append_rows(const Rows& rows, std::size_t r, std::size_t end, double tp, Dof dof) noexcept;
  /// True when the window before row `end` is surely quiet() by a bound on its sums that
  /// needs no square roots (false: undecided, rebuild the window).
  bool surely_quiet(const Rows& rows, const Pending& pend, std::size_t end) const noexcept;
  bool merge_free(const Pending& pend) const noexcept;
  void evict() noexcept;
  void push_window(double t_begin, double cv, double cf) noexcept;
  bool quiet() const noexcept;
  bool is_capped(const WindowEntry& e) const noexcept;
  const Event* finish(Reason reason, double t) noexcept;
  /// c2 [Nm] for a second peak t_v [s] after the candidate's first peak (exp only in decay mode).
  double c2_at(double t_v) const noexcept;
  /// Outcome when t2 has passed: too small if any sub-c2 second peak was seen, else timeout.
  Reason late_reason() const noexcept;

  Params params_;
  int dof_;
  /// params_.c1, then +inf beyond dof (the first-peak kernels' lanes past the last joint) [Nm]
  std::array<double, kMaxJoints> c1_{};
  double e_v_rad_;
  /// Largest contribution of one window entry [kWindowQuantum]: a full window of them still sums
  /// within int64, whatever the input.
  std::int64_t entry_limit_ = 0;
  /// detail::packed_quanta_max(entry_limit_): the fast rounding's range [kWindowQuantum]
  double packed_max_ = 0.0;
  std::size_t window_cap_ = 0;  ///< state_.window.size()
  /// Rows per vector test of step_block's idle scan.
  static constexpr std::size_t kScanRows = 8;
  // detail::all_within reads dof * kScanRows values eight at a time.
  static_assert(kScanRows % 8 == 0);
  /// min(c1_i, kFastLimit) repeated for kScanRows rows: the idle scan's bound on |tau_ext|
  /// (aligned for the packed compares).
  alignas(16) std::array<double, kMaxJoints * kScanRows> scan_limit_{};
  State state_;
  /// Set by step_block around a step_impl whose quiet() it has proven by surely_quiet().
  bool quiet_proven_ = false;
  Event decided_;  ///< the event step_impl returns a pointer to
};

/// Largest s-window buffer a Recognizer allocates [entries].
inline constexpr double kMaxWindowEntries = 1 << 22;

/// Recognizer run over a log: every candidate's outcome, in order.
struct Result {
  std::vector<Event> events;
  std::uint64_t samples = 0;
  std::uint64_t skipped = 0;
};

}  // namespace dteach::recognizer
