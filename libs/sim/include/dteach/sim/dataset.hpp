#pragma once
/// Randomized, labelled datasets from the physical simulator (`dteach synth dataset`,
/// docs/simulator.md "Datasets"): `count` scenarios, each a timeline drawn from the options'
/// distributions (initial pose, locked and force-free stretches by scripted modes, double taps,
/// single taps, pushes and squeezes, collisions, teaching with quick reversals, grip releases,
/// sensor and estimator realism), run in closed loop (scenario.hpp) and streamed into one HDF5
/// file, one log per scenario with its ground-truth labels.
///
/// Determinism: scenario i is drawn only from Rng::stream(seed, i, purpose) and simulated with
/// a sensor seed derived from (seed, i); logs are written in index order. The file's samples
/// and labels are therefore bit-identical for any thread count (and for any count >= i + 1 as
/// far as log i goes).
#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"
#include "dteach/sim/scenario.hpp"
#include "dteach/sim/signals.hpp"

namespace dteach::sim {

inline constexpr std::string_view kDatasetGenerator = "dteach-sim-dataset";
inline constexpr int kDatasetVersion = 1;

/// Relative weights of the events drawn in one kind of stretch (>= 0; normalized).
struct LockedMix {
  double double_tap = 4.0;  ///< toggles to force-free
  double single_tap = 2.0;
  double push = 1.5;
  double squeeze = 0.5;    ///< two opposite pushes on one link
  double collision = 1.0;  ///< a set-point move into an obstacle, scripted e-stop, compliant
};
struct ForceFreeMix {
  double double_tap = 4.0;  ///< toggles to locked
  double single_tap = 1.0;
  double teaching = 3.5;  ///< guidance with 0-2 quick reversals (pseudo double taps), stop, release
  double release = 1.0;   ///< a hand gripping the arm where it is, then letting go
};

struct DatasetOptions {
  int count = 100;           ///< scenarios = logs, 1..1000000
  std::uint64_t seed = 0;    ///< every draw and every sensor stream derives from it
  double duration_s = 20.0;  ///< per scenario [s], 5..3600
  int threads = 1;           ///< worker threads, 1..256 (output does not depend on it)
  double log_hz = 100.0;     ///< log rate [Hz] (divides 1000)
  std::string name = "sim";  ///< logs are named <name>_<index>
  /// Write tau_J and tau_ext_true (true), or only what scoring reads: t, q, dq, tau_ext, state
  /// and the labels (false; 40 % smaller files, e.g. for a CI dataset).
  bool all_channels = true;
  /// How GenerateDataset writes its file (the workers compress the chunks; --compression).
  log::Hdf5WriteOptions hdf5;
  /// Fraction of each joint's range kept free at both ends when drawing the initial pose [-].
  double pose_margin = 0.2;
  Range lead_in_s{1.0, 1.5};  ///< quiet time before the first event [s]
  Range gap_s{0.6, 1.5};      ///< quiet time between events [s]
  // Taps (single and double).
  Range tap_s{0.015, 0.06};  ///< half-sine duration [s]
  /// How hard the human taps: the first tap's peak on the receptor joint as the default observer
  /// would report it (the true J^T F through its 20 ms first-order lag, at the scenario's initial
  /// pose), in units of the recognizer's c1 (Table 2) [-]. The force follows from it.
  Range tap_strength{1.3, 3.0};
  Range tap_peak_n{10.0, 120.0};  ///< bounds of the first tap's peak force [N]
  IntervalDistribution interval;  ///< double tap peak-to-peak interval (default uniform 0.1-0.3 s)
  Range second_ratio{0.85, 1.1};  ///< second tap's peak / first's [-]
  double second_duration_jitter = 0.2;  ///< second tap's duration = first's x (1 +- this) [-]
  // Pushes and squeezes.
  Range push_peak_n{8.0, 30.0};    ///< [N]
  Range push_ramp_s{0.1, 0.5};     ///< [s]
  Range push_plateau_s{0.3, 2.0};  ///< [s]
  // Teaching.
  Range teach_distance_m{0.08, 0.2};       ///< each waypoint's offset [m]
  Range teach_segment_s{1.2, 2.5};         ///< [s] per waypoint
  int teach_max_reversals = 2;             ///< 0..2 reversals per teaching (uniform count)
  Range reversal_s{0.15, 0.3};             ///< [s]
  Range reversal_amplitude_m{0.02, 0.05};  ///< [m]
  // Event mix.
  LockedMix locked;
  ForceFreeMix force_free;
  // Realism, drawn per scenario.
  Range torque_noise_scale{0.5, 2.0};     ///< x the calibration's torque noise [-]
  Range encoder_resolution{0.0, 2.4e-5};  ///< [rad]; 0.5 probability of an exact encoder
  Range velocity_noise{0.0, 1e-3};        ///< [rad/s]
  double p_static_estimator = 0.15;       ///< probability the logged tau_ext is g - tau_J
  double p_mismatched_observer = 0.35;    ///< probability of an observer with scaled inertia
  Range inertia_scale{0.7, 1.3};          ///< [-] for the mismatched observer
  Range mismatched_gain{50.0, 200.0};     ///< its gain [1/s] (higher gains pass more ringing)
  /// Realistic simulation (realism.hpp; default none: exactly the clean dataset). When enabled,
  /// every scenario runs it with its own seed-drawn plant and offsets, and its logged tau_ext is
  /// the realistic observer's (the estimator draws above are made, to keep every other draw
  /// where it was, and then replaced): same events, poses and taps as without it.
  RealismProfile realism;
  /// ConfigError "dataset option <field> = <value>: <constraint>".
  void validate() const;
};

/// Draws scenario `index` of a dataset (deterministic in options and index; not in count or
/// threads). The model gives the joint limits and link names (default Panda if null).
[[nodiscard]] Scenario draw_scenario(const DatasetOptions& options, int index,
                                     const model::RobotModel* model = nullptr);

enum class DatasetStatus : std::uint8_t { ok, unstable };
[[nodiscard]] std::string_view to_string(DatasetStatus s) noexcept;

/// What one scenario of the dataset was.
struct DatasetEntry {
  std::string name;
  std::string estimator;  ///< as in the log's tau_ext_estimator metadata
  long long samples = 0;
  std::array<long long, log::kLabelKindCount> label_counts{};
  std::string events;  ///< the timeline's kinds in order, e.g. "double_tap teaching ..."
};

struct DatasetSummary {
  DatasetStatus status = DatasetStatus::ok;
  std::string message;  ///< one line
  DatasetOptions options;
  std::filesystem::path output;
  std::vector<DatasetEntry> entries;  ///< one per log, index order
  std::array<long long, log::kLabelKindCount> label_counts{};
  long long steps = 0;    ///< physics steps over all scenarios
  long long samples = 0;  ///< log rows written
  double wall_s = 0.0;
  [[nodiscard]] bool ok() const noexcept { return status == DatasetStatus::ok; }
  [[nodiscard]] std::string brief_report() const;
  [[nodiscard]] std::string full_report() const;
};

/// Called by GenerateDataset() from the writing thread after each log is written: (logs done, count).
using DatasetProgress = std::function<void(int done, int count)>;

/// Simulates the dataset and writes it to `output` (HDF5, atomically: a temporary file renamed
/// at the end; nothing is left behind on error or instability). Throws ConfigError (validate())
/// and IoError; the caller checks whether it may replace an existing file. Memory stays
/// bounded: at most 2 x threads finished logs wait for the writer. A numerically unstable
/// scenario stops the run with status unstable, naming it, and writes nothing. Every scenario
/// is drawn for and simulated on `model` (shared read-only by the workers; the default Panda if
/// null), whose provenance the logs record (closed_loop.hpp, kModelMetaKey).
[[nodiscard]] DatasetSummary GenerateDataset(
    const DatasetOptions& options,  // NOLINT(readability-identifier-naming)
    const std::filesystem::path& output, const DatasetProgress& progress = {},
    const model::RobotModel* model = nullptr);

/// Same, returning the logs instead of writing them (tests, small sets).
[[nodiscard]] DatasetSummary GenerateDataset(
    const DatasetOptions& options,  // NOLINT(readability-identifier-naming)
    std::vector<log::JointLog>& logs, const model::RobotModel* model = nullptr);

}  // namespace dteach::sim
