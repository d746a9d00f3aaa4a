#pragma once
// Private to dteach_model: the payload map of YAML files, shared by the calibration's
// `model.payload` (calibration.cpp) and payload files (payload.cpp).
#include <yaml-cpp/yaml.h>

#include <ostream>
#include <string>

#include "dteach/model/model.hpp"

namespace dteach::model::detail {

/// The map `n` at key path `path` (keys name, mass, com, inertia; mass and com required, name
/// and inertia optional), validated as validate_at() does. InputError naming origin, line and key.
[[nodiscard]] Payload parse_payload_map(const std::string& origin, const YAML::Node& n,
                                        const std::string& path);
/// p.validate(), a refusal located at the line of the field of the map `n` it names (the map's
/// own line for a field `n` does not give): InputError "<origin>, line L, column C: payload ...".
void validate_at(const Payload& p, const std::string& origin, const YAML::Node& n);
/// The map's lines, each prefixed by `indent` (after a "payload:" line the caller wrote).
void write_payload_map(std::ostream& o, const Payload& p, const std::string& indent);

}  // namespace dteach::model::detail
