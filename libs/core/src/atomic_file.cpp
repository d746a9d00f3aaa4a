#include "dteach/core/atomic_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <system_error>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/interrupt.hpp"

namespace dteach {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& p) {
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

void refuse_existing_output(const fs::path& target, bool force) {
  std::error_code ec;
  if (fs::is_directory(target, ec)) {
    throw IoError("output '" + target.string() + "' is a directory; expected a file path");
  }
  if (!force && fs::exists(target, ec)) {
    throw IoError("output '" + target.string() + "' already exists; pass --force to overwrite it");
  }
}

void ensure_not_an_input(const fs::path& output, const std::vector<fs::path>& inputs) {
  std::error_code ec;
  for (const auto& in : inputs) {
    if (fs::exists(output, ec) && fs::exists(in, ec) && fs::equivalent(output, in, ec)) {
      throw IoError("output '" + output.string() + "' is the input file '" + in.string() +
                    "'; refusing to overwrite an input");
    }
  }
}

AtomicOutput::AtomicOutput(fs::path target) : target_(std::move(target)) {
  // PID + address make the name unique per process and object; the dot hides it in listings.
  const auto stem = "." + target_.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                    std::to_string(reinterpret_cast<std::uintptr_t>(this));
  temp_ = target_.parent_path() / stem;
  signal_slot_ = detail::register_temporary(temp_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  detail::unregister_temporary(signal_slot_);
}

void AtomicOutput::commit() {
  std::error_code ec;
  fs::rename(temp_, target_, ec);
  if (ec) {
    throw IoError("cannot rename '" + temp_.string() + "' to '" + target_.string() +
                  "': " + ec.message());
  }
  committed_ = true;
  detail::unregister_temporary(std::exchange(signal_slot_, -1));
}

void write_text_file_atomic(const fs::path& target, const std::string& text) {
  AtomicOutput out(target);
  {
    std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!f) throw IoError("cannot open '" + out.temp_path().string() + "' for writing");
    f << text;
    f.flush();
    if (!f) throw IoError("cannot write '" + out.temp_path().string() + "'");
  }
  out.commit();
}

OutputSet::OutputSet(std::filesystem::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (std::filesystem::exists(dir_, ec)) {
    if (!std::filesystem::is_directory(dir_, ec))
      throw IoError("output '" + dir_.string() + "' exists and is not a directory");
    return;
  }
  std::filesystem::create_directories(dir_, ec);
  if (ec) throw IoError("cannot create directory '" + dir_.string() + "': " + ec.message());
  created_dir_ = true;
  signal_slot_ = detail::register_temporary(dir_);
}

OutputSet::~OutputSet() {
  outs_.clear();  // removes the temporaries that were not committed
  if (!committed_ && created_dir_) {
    std::error_code ec;
    std::filesystem::remove(dir_, ec);  // only if empty
  }
  detail::unregister_temporary(signal_slot_);
}

const std::filesystem::path& OutputSet::add(const std::filesystem::path& target) {
  outs_.push_back(std::make_unique<AtomicOutput>(target));
  return outs_.back()->temp_path();
}

void OutputSet::remove_stale(const std::filesystem::path& target) { stale_.push_back(target); }

void OutputSet::commit() {
  for (auto& o : outs_) {
    std::error_code ec;
    if (!std::filesystem::exists(o->temp_path(), ec))
      throw IoError("output '" + o->target().string() + "' was not written");
  }
  for (auto& o : outs_) o->commit();
  committed_ = true;
  detail::unregister_temporary(std::exchange(signal_slot_, -1));
  for (const std::filesystem::path& p : stale_) {
    std::error_code ec;
    std::filesystem::remove(p, ec);
    if (ec) throw IoError("cannot remove the stale output '" + p.string() + "': " + ec.message());
  }
}

}  // namespace dteach
