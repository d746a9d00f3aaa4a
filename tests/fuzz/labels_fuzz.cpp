// Labels sidecar: a fixed valid 7-dof CSV log (2 s at 100 Hz), the input as its run.labels.csv.
#include <string>

#include "fuzz_common.hpp"
#include "log_reader.hpp"

namespace {
std::string valid_log() {
  std::string s = "t,q1,q2,q3,q4,q5,q6,q7,dq1,dq2,dq3,dq4,dq5,dq6,dq7,"
                  "tau_ext1,tau_ext2,tau_ext3,tau_ext4,tau_ext5,tau_ext6,tau_ext7\n";
  for (int i = 0; i <= 200; ++i) {
    s += std::to_string(i * 0.01);
    for (int c = 0; c < 21; ++c) s += ",0";
    s += "\n";
  }
  return s;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const dteach::fuzz::ScratchFile file("run.csv");
  static const std::filesystem::path log = [] {
    const std::string s = valid_log();
    return file.write(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
  }();
  dteach::fuzz::ScratchFile::write_to(file.sibling("run.labels.csv"), data, size);
  dteach::fuzz::expect_documented_errors_only([&] { dteach::fuzz::read_every_log(log, false); });
  return 0;
}
