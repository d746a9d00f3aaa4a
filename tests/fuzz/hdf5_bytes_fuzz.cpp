// HDF5 log reader on raw file bytes (the input is the .h5 file): exploratory, not gated. Mutated
// bytes reach libhdf5's own parsers, which crash on some corrupted object headers (a library
// limitation, docs/reliability.md); hdf5_log fuzzes what our reader decides on structured files.
#include "dteach/behavior/trajectory.hpp"
#include "fuzz_common.hpp"
#include "log_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::fuzz::ScratchFile file("log.h5");
  const auto& path = file.write(data, size);
  dteach::fuzz::expect_documented_errors_only(
      [&] { dteach::fuzz::read_every_log(path, size % 2 == 1); });
  dteach::fuzz::expect_documented_errors_only(
      [&] { static_cast<void>(dteach::behavior::read_trajectory(path)); });
  return 0;
}
