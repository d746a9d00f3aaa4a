// CSV <-> HDF5 conversion: the plan (every check, in the order the command has always made
// them, so the first problem reported stays the same) and its execution on the streaming
// readers and writers.
#include "dteach/log/convert.hpp"

#include <algorithm>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "dteach/core/atomic_file.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"

namespace dteach::log {

namespace {

namespace fs = std::filesystem;

bool path_exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

std::vector<LogRef> select_logs(const ConvertOptions& options) {
  const std::string input = options.input.string();
  const std::vector<fs::path> in{options.input};
  std::vector<LogRef> refs = list_logs(in);
  if (!options.log.empty()) {
    std::string names;
    for (const auto& r : refs) names += (names.empty() ? "'" : ", '") + r.log + "'";
    std::erase_if(refs, [&](const LogRef& r) { return r.log != options.log; });
    if (refs.empty()) {
      throw InputError("input '" + input + "': no log named '" + options.log + "' (it has " +
                       names + ")");
    }
    if (refs.size() > 1) {
      throw InputError("input '" + input + "': " + std::to_string(refs.size()) +
                       " logs are named '" + options.log +
                       "' (in different files); convert one file");
    }
  }
  for (const auto& r : refs) {
    if (r.format != refs.front().format) {
      throw InputError("input '" + input + "': mixes CSV and HDF5 logs ('" +
                       refs.front().file.string() + "', '" + r.file.string() +
                       "'); convert one format at a time");
    }
  }
  return refs;
}

void plan_to_hdf5(ConvertPlan& plan, OutputRule& rule, const std::vector<fs::path>& inputs) {
  rule.add_inputs(inputs);
  const fs::path& out = plan.options.output;
  const std::string e = lower_extension(out);
  if (e != ".h5" && e != ".hdf5") {
    throw ConfigError("output '" + out.string() +
                      (plan.from == Format::rosbag
                           ? "': converting a ROS 2 bag writes HDF5 or CSV; name the output *.h5, "
                             "*.hdf5 or *.csv"
                           : "': converting CSV writes HDF5; name the output *.h5 or *.hdf5"));
  }
  check_output_directory(out);
  rule.add_output(out);
  plan.outputs.push_back(out);
  for (auto& item : plan.items) item.target = out;
}

void plan_to_csv(ConvertPlan& plan, OutputRule& rule, const std::vector<fs::path>& inputs) {
  const fs::path& out = plan.options.output;
  std::error_code ec;
  const bool out_is_dir = fs::is_directory(out, ec);
  // One log goes to OUTPUT itself unless OUTPUT is an existing directory; several go into it.
  plan.into_directory = plan.items.size() > 1 || out_is_dir;
  if (!plan.into_directory) {
    if (lower_extension(out) != ".csv") {
      throw ConfigError("output '" + out.string() +
                        "': converting HDF5 writes CSV; name the output *.csv or a directory");
    }
    plan.items.front().target = out;
  } else {
    // A missing directory is created, but not one named like a file: "-o all.csv" for a
    // multi-log input is a mistake, not a request for a directory called all.csv.
    const std::string e = lower_extension(out);
    if (!out_is_dir && (path_exists(out) || e == ".csv" || e == ".h5" || e == ".hdf5")) {
      throw ConfigError("output '" + out.string() + "': the input has " +
                        std::to_string(plan.items.size()) +
                        " logs, so the output must be a directory (or select one with --log)");
    }
    for (size_t i = 0; i < plan.items.size(); ++i) {
      const LogRef& ref = plan.items[i].source;
      if (ref.log.empty() || ref.log == "." || ref.log == "..") {
        throw InputError("file '" + ref.file.string() + "', log '" + ref.log +
                         "': name cannot be used as a CSV file name");
      }
      const fs::path t = out / (ref.log + ".csv");
      const auto earlier = plan.items.begin() + static_cast<std::ptrdiff_t>(i);
      if (std::any_of(plan.items.begin(), earlier,
                      [&t](const ConvertItem& item) { return item.target == t; })) {
        throw InputError("file '" + ref.file.string() + "', log '" + ref.log +
                         "': an earlier log of the input has the same name, and both would be " +
                         t.string() + "; convert the files one at a time");
      }
      plan.items[i].target = t;
    }
  }
  // A log's own labels sidecar is where its CSV's sidecar goes when the CSV is written beside it
  // with the same stem (X.h5 -> X.csv, both X.labels.csv): the reader takes the sidecar's labels
  // into the log (refusing ones that differ from the log's own) and the writer writes the log's
  // labels back, so nothing it holds is lost. It is an output like the others (--force, once).
  // An input is exempt when one item's two sidecars are both it, so the items whose two are one
  // file give the exempt identities: each file is looked at once, not once per input.
  std::set<OutputRule::Identity> own;
  for (const ConvertItem& item : plan.items) {
    OutputRule::Identity read = file_identity(labels_sidecar_path(item.source.file));
    if (read == file_identity(csv_labels_path(item.target))) own.insert(std::move(read));
  }
  for (const fs::path& f : inputs) {
    if (!own.contains(file_identity(f))) rule.add_input(f);
  }
  for (const auto& item : plan.items) {
    rule.add_output(item.target);
    // CsvWriter replaces or removes the sidecar too, so it counts as part of the output.
    rule.add_output(csv_labels_path(item.target));
    plan.outputs.push_back(item.target);
    plan.outputs.push_back(csv_labels_path(item.target));
  }
  // A directory named for the logs is created; a file's directory must be there already, as for
  // every other output (it was created silently).
  if (!plan.into_directory) check_output_directory(out);
  plan.directory = plan.into_directory         ? out
                   : out.parent_path().empty() ? fs::path(".")
                                               : out.parent_path();
}

std::string convert_message(const ConvertSummary& s) {
  const size_t n = s.plan.items.size();
  const char* from = s.plan.from == Format::csv    ? " CSV"
                     : s.plan.from == Format::hdf5 ? " HDF5"
                                                   : " ROS 2 bag";
  return "converted " + std::to_string(n) + from +
         (n == 1 ? " log (" : " logs (") + std::to_string(s.samples) + " samples) into '" +
         s.plan.options.output.string() + "'";
}

}  // namespace

void ConvertOptions::validate() const {
  const Validator v("convert option");
  if (block_rows < 1) v.fail("block_rows", std::to_string(block_rows), "must be >= 1");
  hdf5.validate();
}

ConvertPlan PlanConvert(const ConvertOptions& options) {  // NOLINT(readability-identifier-naming)
  options.validate();
  ConvertPlan plan;
  plan.options = options;
  const fs::path& in = options.input;
  const fs::path& out = options.output;
  // Before anything else, so even --force never replaces the data being converted.
  // (Forced, as only the input guard may speak yet: each actual target is checked below.)
  const std::vector<fs::path> inputs = input_files(std::vector<fs::path>{in});
  std::error_code ec;
  if (!fs::is_directory(out, ec)) {
    OutputRule guard(true);
    guard.add_inputs(inputs);
    guard.add_output(out);
  }
  OutputRule rule(options.force);  // its inputs: plan_to_hdf5 / plan_to_csv

  const std::vector<LogRef> refs = select_logs(options);
  if (refs.empty()) throw InputError("input '" + in.string() + "': contains no logs");
  for (const auto& ref : refs) plan.items.push_back({ref, {}});

  plan.from = refs.front().format;
  if (plan.from == Format::rosbag) {
    // A bag converts either way: HDF5 unless the output names a CSV file or a directory.
    const std::string e = lower_extension(out);
    plan.to = (e == ".csv" || fs::is_directory(out, ec)) ? Format::csv : Format::hdf5;
  } else {
    plan.to = plan.from == Format::csv ? Format::hdf5 : Format::csv;
  }
  if (plan.to == Format::hdf5 && options.plain) {
    throw ConfigError("convert option plain = true: a plain CSV is written from an HDF5 input; '" +
                      in.string() + "' is " +
                      (plan.from == Format::csv
                           ? "CSV, converted to HDF5"
                           : "a bag, converted to HDF5 (to CSV when -o names a .csv file or a "
                             "directory)"));
  }
  if (plan.to == Format::hdf5) {
    plan_to_hdf5(plan, rule, inputs);
  } else {
    plan_to_csv(plan, rule, inputs);
  }
  return plan;
}

ConvertSummary Convert(const ConvertPlan& plan) {  // NOLINT(readability-identifier-naming)
  ConvertSummary summary;
  summary.plan = plan;
  const ConvertOptions& o = plan.options;
  const ReadOptions read{.allow_nan = o.allow_nan, .columns = o.columns, .bag = o.bag};
  if (plan.to == Format::hdf5) {
    // The writer publishes the file only on commit(): a bad log anywhere leaves no output.
    try {
      Hdf5Writer writer(o.output, o.hdf5);
      SampleBlock block;
      for (const auto& item : plan.items) {
        auto reader = open_log(item.source, read);
        const LogHeader& h = reader->header();
        Metadata meta = h.meta;
        // The group is named after the CSV file, as list_logs names it.
        meta.name = item.source.log;
        writer.begin_log(meta, h.layout, h.samples);
        while (reader->next(block, o.block_rows)) writer.append(block);
        writer.end_log(h.labels);
        summary.samples += h.samples;
        summary.non_finite += reader->non_finite_count();
      }
      writer.commit();
    } catch (const Error& e) {
      rethrow_for_target(e, o.output, o.output);  // the writer's temporary, named as the output
    }
  } else {
    // The CSVs (and sidecars) are one output set: a bad log found while writing the third, a
    // full disk or an interruption leaves none of them, and no directory this run created.
    OutputSet outs(plan.directory);
    for (const auto& item : plan.items) {
      auto reader = open_log(item.source, read);
      stage_csv(outs, item.target, *reader, o.block_rows, {.plain = o.plain});
      summary.samples += reader->header().samples;
      summary.non_finite += reader->non_finite_count();
    }
    outs.commit();
  }
  summary.message = convert_message(summary);
  return summary;
}

ConvertSummary Convert(const ConvertOptions& options) {  // NOLINT(readability-identifier-naming)
  return Convert(PlanConvert(options));
}

}  // namespace dteach::log
