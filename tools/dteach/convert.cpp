// dteach convert INPUT -o OUTPUT [--log NAME] [--allow-nan] [--force]
//
// CSV -> HDF5: one CSV log, or a directory of them, into one HDF5 file (a group per log).
// HDF5 -> CSV: one log into OUTPUT (a .csv file), several into OUTPUT as a directory.
// Both directions are lossless: CSV holds shortest round-trip doubles, HDF5 raw float64.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct ConvertArgs {
  std::string input;
  std::string output;
  std::string log;  ///< empty: every log of the input
  bool allow_nan = false;
  bool force = false;
};

// Rows per block when streaming either way: a few MB per block for a 7-joint arm.
constexpr log::Index kBlockRows = 65536;

bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

std::vector<log::LogRef> select_logs(const ConvertArgs& args) {
  const std::vector<fs::path> in{args.input};
  std::vector<log::LogRef> refs = log::list_logs(in);
  if (!args.log.empty()) {
    std::string names;
    for (const auto& r : refs) names += (names.empty() ? "'" : ", '") + r.log + "'";
    std::erase_if(refs, [&](const log::LogRef& r) { return r.log != args.log; });
    if (refs.empty()) {
      throw InputError("input '" + args.input + "': no log named '" + args.log + "' (it has " +
                       names + ")");
    }
    if (refs.size() > 1) {
      throw InputError("input '" + args.input + "': " + std::to_string(refs.size()) +
                       " logs are named '" + args.log + "' (in different files); convert one file");
    }
  }
  for (const auto& r : refs) {
    if (r.format != refs.front().format) {
      throw InputError("input '" + args.input + "': mixes CSV and HDF5 logs ('" +
                       refs.front().file.string() + "', '" + r.file.string() +
                       "'); convert one format at a time");
    }
  }
  return refs;
}

void csv_to_hdf5(const std::vector<log::LogRef>& refs, const fs::path& out,
                 const log::ReadOptions& options, OutputRule& rule) {
  const std::string e = lower_extension(out);
  if (e != ".h5" && e != ".hdf5") {
    throw ConfigError("output '" + out.string() +
                      "': converting CSV writes HDF5; name the output *.h5 or *.hdf5");
  }
  rule.add_output(out);
  // The writer publishes the file only on commit(): a bad log anywhere leaves no output.
  log::Hdf5Writer writer(out);
  log::SampleBlock block;
  for (const auto& ref : refs) {
    auto reader = log::open_log(ref, options);
    const log::LogHeader& h = reader->header();
    log::Metadata meta = h.meta;
    meta.name = ref.log;  // the group is named after the CSV file, as list_logs names the log
    writer.begin_log(meta, h.layout);
    while (reader->next(block, kBlockRows)) writer.append(block);
    writer.end_log(h.labels);
  }
  writer.commit();
}

void hdf5_to_csv(const std::vector<log::LogRef>& refs, const fs::path& out,
                 const log::ReadOptions& options, OutputRule& rule) {
  std::error_code ec;
  const bool out_is_dir = fs::is_directory(out, ec);
  // One log goes to OUTPUT itself unless OUTPUT is an existing directory; several go into it.
  const bool into_dir = refs.size() > 1 || out_is_dir;
  std::vector<fs::path> targets;
  if (!into_dir) {
    if (lower_extension(out) != ".csv") {
      throw ConfigError("output '" + out.string() +
                        "': converting HDF5 writes CSV; name the output *.csv or a directory");
    }
    targets.push_back(out);
  } else {
    // A missing directory is created, but not one named like a file: "-o all.csv" for a
    // multi-log input is a mistake, not a request for a directory called all.csv.
    const std::string e = lower_extension(out);
    if (!out_is_dir && (path_exists(out) || e == ".csv" || e == ".h5" || e == ".hdf5")) {
      throw ConfigError("output '" + out.string() + "': the input has " +
                        std::to_string(refs.size()) +
                        " logs, so the output must be a directory (or select one with --log)");
    }
    for (const auto& ref : refs) {
      if (ref.log.empty() || ref.log == "." || ref.log == "..") {
        throw InputError("file '" + ref.file.string() + "', log '" + ref.log +
                         "': name cannot be used as a CSV file name");
      }
      const fs::path t = out / (ref.log + ".csv");
      if (std::find(targets.begin(), targets.end(), t) != targets.end()) {
        throw InputError("file '" + ref.file.string() + "', log '" + ref.log +
                         "': an earlier log of the input has the same name, and both would be " +
                         t.string() + "; convert the files one at a time");
      }
      targets.push_back(t);
    }
  }
  for (const auto& t : targets) {
    rule.add_output(t);
    // CsvWriter replaces or removes the sidecar too, so it counts as part of the output.
    rule.add_output(log::csv_labels_path(t));
  }

  // The CSVs (and sidecars) are one output set: a bad log found while writing the third, a full
  // disk or an interruption leaves none of them, and no directory this run created.
  OutputSet outs(into_dir ? out : out.parent_path().empty() ? fs::path(".") : out.parent_path());
  for (size_t i = 0; i < refs.size(); ++i) {
    auto reader = log::open_log(refs[i], options);
    log::stage_csv(outs, targets[i], *reader, kBlockRows);
  }
  outs.commit();
}

void run_convert(const ConvertArgs& args) {
  const fs::path in = args.input;
  const fs::path out = args.output;
  // Before anything else, so even --force never replaces the data being converted.
  // (Forced, as only the input guard may speak yet: each actual target is checked below.)
  const std::vector<fs::path> inputs = log::input_files(std::vector<fs::path>{in});
  std::error_code ec;
  if (!fs::is_directory(out, ec)) {
    OutputRule guard(true);
    guard.add_inputs(inputs);
    guard.add_output(out);
  }
  OutputRule outputs(args.force);
  outputs.add_inputs(inputs);

  const std::vector<log::LogRef> refs = select_logs(args);
  if (refs.empty()) throw InputError("input '" + args.input + "': contains no logs");

  const log::ReadOptions options{.allow_nan = args.allow_nan};
  if (refs.front().format == log::Format::csv) {
    csv_to_hdf5(refs, out, options, outputs);
  } else {
    hdf5_to_csv(refs, out, options, outputs);
  }
}

}  // namespace

void register_convert(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* sub = app.add_subcommand(
      "convert", "Convert CSV logs to one HDF5 file, or HDF5 logs to CSV (lossless)");
  sub->add_option("input", args->input, "A CSV log, a directory of CSV logs, or an HDF5 file")
      ->required();
  sub->add_option("-o,--output", args->output,
                  "Output: *.h5 for CSV input; *.csv or a directory for HDF5 input")
      ->required();
  sub->add_option("--log", args->log, "Convert only the log with this name");
  sub->add_flag("--allow-nan", args->allow_nan, "Accept NaN/Inf samples (kept as they are)");
  sub->add_flag("--force", args->force, "Overwrite existing output files");
  sub->callback([args] { run_convert(*args); });
}

}  // namespace dteach::cli
