// Every YAML loader on the same text: recognizer params, controller params, calibration (model),
// payload file, scenario (and its check against the Panda), signal generator options, realism profile. Each must accept it or refuse it with a located dteach
// error.
#include <string>

#include "dteach/controller/params_io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/sim/realism.hpp"
#include "dteach/sim/scenario.hpp"
#include "dteach/sim/signals.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using dteach::fuzz::expect_documented_errors_only;
  static const dteach::fuzz::ScratchFile file("in.yaml");
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto& path = file.write(data, size);
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::recognizer::parse_params(text, "in.yaml")); });
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::recognizer::parse_param_sets(text, "in.yaml")); });
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::controller::parse_params(text, "in.yaml")); });
  expect_documented_errors_only([&] { static_cast<void>(dteach::model::load_calibration(path)); });
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::model::parse_payload(text, "file 'in.yaml'")); });
  // A scenario that parses is checked against the Panda too (the refusals of taps past the end,
  // of no force, of angles in degrees live there).
  expect_documented_errors_only([&] {
    static const dteach::model::RobotModel panda = dteach::model::RobotModel::panda();
    dteach::sim::parse_scenario(text, "in.yaml").validate(panda);
  });
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::sim::options_from_yaml(text, {}, "config 'in.yaml'")); });
  expect_documented_errors_only(
      [&] { static_cast<void>(dteach::sim::parse_realism(text, "file 'in.yaml'")); });
  return 0;
}
