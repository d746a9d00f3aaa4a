// Runs a harness's LLVMFuzzerTestOneInput on every file of the given files and directories
// (recursively, in sorted order), without libFuzzer: the regression corpus becomes an ordinary
// test with any compiler. Prints one line per directory and the count; exit 0 when every input
// passed (a finding aborts the process, naming nothing more than the sanitizer or the harness
// says, so the input is printed before it runs). With DTEACH_REPLAY_MAX_RSS_MB set, the peak
// resident memory of the whole replay must stay below it (crafted files that ask for GBs).
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const fs::path p = argv[i];
    if (fs::is_directory(p)) {
      for (const auto& e : fs::recursive_directory_iterator(p))
        if (e.is_regular_file() && e.path().filename() != "README.md") files.push_back(e.path());
    } else if (fs::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "replay: %s is neither a file nor a directory\n", argv[i]);
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "replay: no inputs\n");
    return 2;
  }
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", f.c_str(), bytes.size());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  if (const char* limit = std::getenv("DTEACH_REPLAY_MAX_RSS_MB")) {
    // VmHWM: the peak resident set of this process [kB].
    std::ifstream status("/proc/self/status");
    long long peak_kb = -1;
    for (std::string line; std::getline(status, line);) {
      if (line.rfind("VmHWM:", 0) == 0) peak_kb = std::atoll(line.c_str() + 6);
    }
    const long long max_mb = std::atoll(limit);
    std::printf("replay: peak RSS %lld MB (limit %lld MB)\n", peak_kb / 1024, max_mb);
    if (peak_kb < 0 || peak_kb / 1024 > max_mb) {
      std::fprintf(stderr, "replay: peak RSS %lld kB is above the %lld MB limit\n", peak_kb,
                   max_mb);
      return 1;
    }
  }
  std::printf("replay: %zu inputs passed\n", files.size());
  return 0;
}
