// URDF loading: the input is the URDF text, built into the panda_link0 -> panda_link8 chain with
// the Panda's calibration (the seed corpus holds the Panda URDF, so mutations stay near a chain
// that loads).
#include <string>

#include "dteach/model/model.hpp"
#include "fuzz_common.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::model::Calibration calibration =
      dteach::model::RobotModel::panda().calibration();
  const std::string xml(reinterpret_cast<const char*>(data), size);
  dteach::fuzz::expect_documented_errors_only([&] {
    static_cast<void>(dteach::model::RobotModel::from_urdf(xml, "panda_link0", "panda_link8",
                                                           calibration, "fuzz.urdf"));
  });
  return 0;
}
