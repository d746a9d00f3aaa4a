// dteach synth dataset (options and defaults: `dteach synth dataset --help`).
//
// Randomized closed-loop scenarios of the flexible-joint Panda simulator, one labelled log each,
// streamed into one HDF5 file (libs/sim dataset.hpp; docs/simulator.md, "Datasets").
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/sim/dataset.hpp"
#include "dteach/sim/realism.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"
#include "synth_realism.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct DatasetArgs {
  int count = 0;
  std::uint64_t seed = 0;
  double duration_s = 20.0;
  std::string threads = "auto";
  RangeOption interval;      ///< [s]
  RangeOption second_ratio;  ///< [-]
  std::string name = "sim";
  std::string output;
  double double_tap_weight = 0.0;
  const CLI::Option* double_tap_weight_opt = nullptr;  ///< not given: the default mix
  bool scoring_channels = false;
  bool progress = false;
  bool force = false;
  std::string compression;  ///< --compression
  bool full_report = false;
  std::string realism = "none";
  ModelArgs model;
};

void run_dataset(const DatasetArgs& a) {
  sim::DatasetOptions o;
  o.count = a.count;
  o.seed = a.seed;
  o.duration_s = a.duration_s;
  o.threads = thread_count(a.threads);
  o.name = a.name;
  o.all_channels = !a.scoring_channels;
  // Any value given, checked by DatasetOptions::validate() (no sentinel a value could hit).
  if (a.double_tap_weight_opt->count() > 0)
    o.locked.double_tap = o.force_free.double_tap = a.double_tap_weight;
  // The default is the example (order and bounds are DatasetOptions::validate()'s).
  a.interval.apply("synth dataset", format_range(o.interval.range), o.interval.range);
  a.second_ratio.apply("synth dataset", format_range(o.second_ratio), o.second_ratio);
  o.realism = realism_profile(a.realism);
  o.hdf5 = hdf5_write_options(a.compression);
  o.validate();

  const fs::path out(a.output);
  const LogTarget kind = log_target(out, {LogTarget::hdf5});
  OutputPlan plan(a.force);
  plan.hdf5(hdf5_write_options(a.compression));
  std::vector<fs::path> inputs = a.model.files();
  for (const fs::path& f : realism_files(a.realism)) inputs.push_back(f);
  plan.inputs(inputs).log(out, kind);
  const std::optional<model::RobotModel> m = load_model(a.model);

  sim::DatasetProgress progress;
  if (Progress bar = progress_bar(a.progress, "logs")) progress = std::move(bar);
  // The generator writes the set's temporary: what it throws or reports names the output.
  sim::DatasetSummary s;
  plan.stage_with(out, [&](const fs::path& temp) {
    s = sim::GenerateDataset(o, temp, progress, model_ptr(m));
    if (!s.ok())
      throw Error("synth dataset: " + std::string(sim::to_string(s.status)) + ": " + s.message);
  });
  const std::string realism_note =
      o.realism.enabled() ? "realism: " + o.realism.name +
                                " (each log's plant, offsets and drift drawn from its seed; "
                                "metadata sim_realism)\n"
                          : "";
  plan.commit((a.full_report ? s.full_report() : s.brief_report()) + model_line(m) +
              realism_note + "wrote " + out.string() + "\n");
}

}  // namespace

void register_synth_dataset(CLI::App& synth) {
  auto a = std::make_shared<DatasetArgs>();
  CLI::App* cmd = synth.add_subcommand(
      "dataset",
      "Randomized closed-loop scenarios (flexible-joint Panda, cascade controller, estimator; "
      "double taps, single taps, pushes, squeezes, collisions, teaching with quick reversals, "
      "grip releases, sensor and model realism) into one labelled HDF5 file (libs/sim)");
  // Options not given (a range, a negative weight) keep the library's defaults, shown from them.
  // A pair is shown as it is typed (LO,HI=0.1,0.3) and read by RangeOption, so a bad one (an
  // empty one too) is refused naming the command and the option, as `synth signals` does.
  const sim::DatasetOptions d;
  cmd->add_option("--count", a->count, "Number of scenarios (= logs)")
      ->transform(whole_number<int>())
      ->required()
      ->type_name("N");
  add_seed_option(*cmd, a->seed, "Random seed; the same seed gives the same samples and labels")
      ->required();
  cmd->add_option("--duration", a->duration_s, "Length of each scenario [s]")
      ->type_name("S")
      ->capture_default_str();
  add_threads_option(*cmd, a->threads,
                     "Worker threads (auto: all hardware threads); the output does not depend on "
                     "it");
  add_range_option(*cmd, "--interval", a->interval, d.interval.range,
                   "Double-tap peak-to-peak interval, drawn uniformly from LO,HI [s]");
  add_range_option(*cmd, "--second-ratio", a->second_ratio, d.second_ratio,
                   "Second tap's peak / first's of a double tap, drawn uniformly from LO,HI [-]");
  a->double_tap_weight_opt =
      cmd->add_option(
             "--double-tap-weight", a->double_tap_weight,
             "Relative weight of double taps in both stretches (the other events' weights: "
             "locked single tap 2, push 1.5, squeeze 0.5, collision 1; force-free single tap "
             "1, teaching 3.5, release 1)")
          ->type_name("X")
          ->default_str(format_shortest(d.locked.double_tap));
  cmd->add_option("--name", a->name, "Log name prefix: <name>_000000, ...")
      ->type_name("NAME")
      ->capture_default_str();
  add_output_option(*cmd, a->output, "Output HDF5 file (.h5, .hdf5)");
  add_compression_option(*cmd, a->compression);
  cmd->add_flag(
      "--scoring-channels", a->scoring_channels,
      "Write only t, q, dq, tau_ext, state and labels (no tau_J, tau_ext_true): smaller files");
  add_realism_option(*cmd, a->realism, "");
  add_model_options(*cmd, a->model);
  add_progress_flag(*cmd, a->progress);
  cmd->add_flag("--force", a->force, "Overwrite an existing output file");
  cmd->add_flag("--full-report", a->full_report, "Print one line per log (estimator, events)");
  cmd->callback([a] { run_dataset(*a); });
}

}  // namespace dteach::cli
