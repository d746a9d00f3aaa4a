// CSV log reader: the input is the log file itself (no sidecar).
#include "fuzz_common.hpp"
#include "log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::fuzz::ScratchFile file("log.csv");
  const auto& path = file.write(data, size);
  dteach::fuzz::expect_documented_errors_only(
      [&] { dteach::fuzz::read_every_log(path, size % 2 == 1); });
  return 0;
}
