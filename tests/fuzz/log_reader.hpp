#pragma once
// Reads every log of a file the way the commands do: list, open, stream in small blocks (so block
// boundaries are exercised), then inspect it again from the start.
#include <filesystem>

#include "dteach/log/inspect.hpp"
#include "dteach/log/io.hpp"

namespace dteach::fuzz {

inline void read_every_log(const std::filesystem::path& file, bool allow_nan) {
  const std::filesystem::path paths[] = {file};
  log::ReadOptions options;
  options.allow_nan = allow_nan;
  for (const log::LogRef& ref : log::list_logs(paths)) {
    {
      auto reader = log::open_log(ref, options);
      log::SampleBlock block;
      while (reader->next(block, 5)) {
      }
    }
    auto reader = log::open_log(ref, options);
    static_cast<void>(log::inspect(*reader, 64));
  }
}

}  // namespace dteach::fuzz
