#pragma once
/// What `dteach identify` writes from an IdentifySummary: the terminal report, the JSON report,
/// the identified calibration file, and the held-out comparison of the initial and identified
/// models (docs/identification.md).
#include <span>
#include <string>
#include <vector>

#include "dteach/identification/identify.hpp"
#include "dteach/log/log.hpp"
#include "dteach/model/model.hpp"

namespace dteach::identification {

/// The initial and the identified model on held-out logs, contact-free samples only.
struct HoldoutReport {
  EvaluationReport initial;
  EvaluationReport identified;
  /// 100 (1 - identified / initial) of the overall tau_J residual RMS [%]; 0 when the initial
  /// one is 0.
  [[nodiscard]] double improvement_percent() const;
};

/// Evaluates `initial` and `initial` with `summary.calibration` on `logs` (evaluate()).
[[nodiscard]] HoldoutReport evaluate_holdout(const IdentifyOptions& options,
                                             const model::RobotModel& initial,
                                             const IdentifySummary& summary,
                                             std::span<const log::JointLog> logs);

/// The terminal report: `summary.full_report()` when `full`, else its brief_report() line, the
/// warnings, one line per joint's elasticity and the verdict on the recognizer's `a`; then, when
/// `holdout` is given, the per-joint residual RMS table before -> after.
[[nodiscard]] std::string report_text(const IdentifySummary& summary, bool full,
                                      const HoldoutReport* holdout = nullptr);

/// The JSON report: status, message, samples, rate_hz, warnings, the inertial problem's rank and
/// condition number, training residuals, every parameter (initial, value, stddev or null), the
/// elasticity with the verdict on `a` (when identified) and `holdout` (when given). One document
/// with a final newline.
[[nodiscard]] std::string report_json(const IdentifySummary& summary,
                                      const HoldoutReport* holdout = nullptr);

/// Where an identified calibration comes from.
struct CalibrationProvenance {
  std::vector<std::string> logs;  ///< the training logs as given (header comment)
  std::string init_file;          ///< the initial calibration file as given (header, messages)
  std::string init_text;          ///< its content
};

/// The identified calibration file: a comment header naming the logs, the initial file and the
/// brief report; the identified `model:` section (model::to_yaml); then every other top-level
/// section of the initial file (recognizer:, controller:, tuning:, ...) with its values as they
/// were, re-emitted by yaml-cpp in the file's order (their comments are not kept). InputError
/// naming the initial file when its text is not a YAML map.
[[nodiscard]] std::string calibration_yaml(const IdentifySummary& summary,
                                           const CalibrationProvenance& provenance);

/// The recognizer's `a` from the `recognizer:` section of a calibration file's text, loaded and
/// validated as recognizer parameters (errors name `origin`); 0 when the file has no such section
/// (IdentifyOptions::recognizer_a then means Table 2's 0.99).
[[nodiscard]] double recognizer_a_of(const std::string& calibration_text,
                                     const std::string& origin);

}  // namespace dteach::identification
