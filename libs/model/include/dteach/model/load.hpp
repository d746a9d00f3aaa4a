#pragma once
// Loading the robot model a command or a Python call names: a calibration alone (on the built-in
// Panda URDF), a calibration with a URDF chain, a payload on the flange, or nothing (the caller's
// default). One place, so the provenance string a simulated log records (sim_model) and the
// payload spellings are the same from the CLI and from Python.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "dteach/model/model.hpp"

namespace dteach::model {

/// What names a robot model (the commands' --calibration, --urdf, --base-link, --tip-link and
/// --payload).
struct ModelSource {
  std::filesystem::path calibration;  ///< calibration YAML (its `model:` section); empty = none
  std::filesystem::path urdf;         ///< robot URDF; empty = the embedded calibration/panda.urdf
  std::string base_link = "panda_link0";  ///< chain base link in `urdf`
  std::string tip_link = "panda_link8";   ///< chain tip link in `urdf`
  /// M,X,Y,Z (a point mass [kg] at [m] in the flange frame), a preset name (payload_presets())
  /// or a payload YAML file; empty = the calibration's (none for the Panda). Replaces the
  /// calibration's payload.
  std::string payload;
};

/// The model `source` names, its calibration().source recording where every part came from
/// ("<calibration> on <urdf>; payload <describe()>"). nullopt when `source` names nothing (no
/// calibration and no payload): the caller's default applies. ConfigError for a URDF without a
/// calibration or a bad payload (naming `option`), InputError for unreadable files.
[[nodiscard]] std::optional<RobotModel> load_model(const ModelSource& source,
                                                   std::string_view option = "--payload");

/// A payload spelled as `ModelSource::payload` says. ConfigError naming `option` and the text.
[[nodiscard]] Payload parse_payload_arg(const std::string& text,
                                        std::string_view option = "--payload");

}  // namespace dteach::model
