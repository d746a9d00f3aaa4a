// Loading the model a command names (ModelSource): calibration, URDF chain and payload, with the
// provenance string the simulated logs record.
#include "dteach/model/load.hpp"

#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach::model {

namespace {

std::string preset_list() {
  std::string presets;
  for (const std::string& p : payload_presets()) presets += (presets.empty() ? "" : ", ") + p;
  return presets;
}

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
  while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
  return s;
}

}  // namespace

Payload parse_payload_arg(const std::string& text, std::string_view option) {
  const std::string opt(option);
  if (std::optional<Payload> p = payload_preset(text)) return *p;
  if (text.find(',') == std::string::npos) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(text, ec)) {
      throw ConfigError(opt + " '" + text + "': not a preset (" + preset_list() +
                        "), not M,X,Y,Z and no such file");
    }
    Payload p = load_payload(text);
    if (p.name.empty()) p.name = text;
    return p;
  }
  std::vector<double> v;
  std::string_view rest = text;
  while (true) {
    const auto comma = rest.find(',');
    const std::string_view item = trimmed(rest.substr(0, comma));
    const std::optional<double> x = parse_finite(item);
    if (!x) {
      throw ConfigError(opt + " '" + text + "': '" + std::string(item) +
                        "' is not a finite number (expected M,X,Y,Z: mass [kg], CoM [m] in the "
                        "flange frame)");
    }
    v.push_back(*x);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  if (v.size() != 4) {
    throw ConfigError(opt + " '" + text + "': " + std::to_string(v.size()) +
                      " numbers, expected 4: M,X,Y,Z (mass [kg], CoM [m] in the flange frame)");
  }
  Payload p;
  p.name = text;
  p.mass = v[0];
  p.com = Eigen::Vector3d(v[1], v[2], v[3]);
  try {
    p.validate();
  } catch (const ConfigError& e) {
    throw ConfigError(opt + ": " + std::string(e.what()));
  }
  return p;
}

std::optional<RobotModel> load_model(const ModelSource& source, std::string_view option) {
  if (source.calibration.empty()) {
    if (!source.urdf.empty()) {
      throw ConfigError("--urdf '" + source.urdf.string() +
                        "': needs --calibration FILE (a URDF carries no joint calibration)");
    }
    if (source.payload.empty()) return std::nullopt;
    // The built-in Panda with a load on its flange.
    const RobotModel panda = RobotModel::panda();
    Calibration c = panda.calibration();
    c.payload = parse_payload_arg(source.payload, option);
    c.source = "the built-in Panda (calibration/panda.urdf, calibration/panda.yaml); payload " +
               c.payload->describe();
    return panda.with_calibration(std::move(c), std::string(option));
  }
  const std::string cal = source.calibration.string();
  const std::string origin = "file '" + cal + "'";
  RobotModel m = source.urdf.empty()
                     ? RobotModel::panda().with_calibration(load_calibration(source.calibration), origin)
                     : RobotModel::from_files(source.urdf, source.calibration, source.base_link,
                                              source.tip_link);
  // Provenance for the logs simulated with it (libs/sim records the calibration's source).
  Calibration c = m.calibration();
  const std::string on = source.urdf.empty() ? "the built-in calibration/panda.urdf"
                                             : source.urdf.string() + " (" + source.base_link +
                                                   " -> " + source.tip_link + ")";
  c.source = cal + " on " + on + (c.source.empty() ? "" : "; " + c.source);
  if (!source.payload.empty()) c.payload = parse_payload_arg(source.payload, option);
  if (c.payload) c.source += "; payload " + c.payload->describe();
  return m.with_calibration(std::move(c), origin);
}

}  // namespace dteach::model
