#include "dteach/behavior/outputs.hpp"

#include "dteach/core/error.hpp"

namespace dteach::behavior {

namespace fs = std::filesystem;

OutputSet::OutputSet(fs::path dir) : dir_(std::move(dir)) {
  std::error_code ec;
  if (fs::exists(dir_, ec)) {
    if (!fs::is_directory(dir_, ec))
      throw IoError("output '" + dir_.string() + "' exists and is not a directory");
    return;
  }
  fs::create_directories(dir_, ec);
  if (ec) throw IoError("cannot create directory '" + dir_.string() + "': " + ec.message());
  created_dir_ = true;
}

OutputSet::~OutputSet() {
  outs_.clear();  // removes the temporaries that were not committed
  if (!committed_ && created_dir_) {
    std::error_code ec;
    fs::remove(dir_, ec);  // only if empty
  }
}

const fs::path& OutputSet::add(const fs::path& target) {
  outs_.push_back(std::make_unique<AtomicOutput>(target));
  return outs_.back()->temp_path();
}

void OutputSet::remove_stale(const fs::path& target) { stale_.push_back(target); }

void OutputSet::commit() {
  for (auto& o : outs_) {
    std::error_code ec;
    if (!fs::exists(o->temp_path(), ec))
      throw IoError("output '" + o->target().string() + "' was not written");
  }
  for (auto& o : outs_) o->commit();
  committed_ = true;
  for (const fs::path& p : stale_) {
    std::error_code ec;
    fs::remove(p, ec);
    if (ec) throw IoError("cannot remove the stale output '" + p.string() + "': " + ec.message());
  }
}

std::string timeline_text(const fs::path& target, std::span<const Event> events) {
  const std::string ext = lower_extension(target);
  if (ext == ".csv") return timeline_csv(events);
  if (ext == ".json") return timeline_json(events);
  throw ConfigError("timeline output '" + target.string() + "': name a .csv or a .json file");
}

}  // namespace dteach::behavior
