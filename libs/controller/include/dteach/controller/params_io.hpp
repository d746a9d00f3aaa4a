#pragma once
/// Controller gains in YAML calibration files: the `controller:` map (calibration/*.yaml).
#include <filesystem>
#include <string>

#include "dteach/controller/controller.hpp"

namespace dteach::controller {

/// Reads the `controller:` map of a calibration YAML file: the per-joint lists kp_position,
/// kp_compliant, kd, k_torque, k_velocity, tau_max (required, one entry per joint; their length
/// is the dof) and the scalars estop_speed, estop_band (optional, defaults of Params). Other
/// top-level sections (e.g. `model:`) are ignored; unknown keys inside `controller:` are errors.
/// Validated. InputError naming the file and key on failure.
[[nodiscard]] Params load_params(const std::filesystem::path& file);
/// Same from YAML text (`origin` names it in messages).
[[nodiscard]] Params parse_params(const std::string& yaml_text, const std::string& origin);
/// YAML text of a calibration file holding `params` (round-trips bit-exactly through parse).
[[nodiscard]] std::string to_yaml(const Params& params, const std::string& comment = "");

/// The Franka Emika Panda gains: calibration/panda-controller.yaml, compiled into the library.
[[nodiscard]] Params panda_params();
/// The text of calibration/panda-controller.yaml as compiled in.
[[nodiscard]] const std::string& panda_params_yaml();

}  // namespace dteach::controller
