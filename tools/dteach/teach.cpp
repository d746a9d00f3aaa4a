// dteach teach (options and defaults: `dteach teach --help`).
//
// A simulated teaching session (Fig. 10 in closed loop, libs/sim session.hpp): writes
// DIR/log.h5 (state column = the machine's state), DIR/timeline.csv and DIR/trajectory.h5 (one
// group per saved segment; with --force and no segment taught an old one is removed) and prints
// the timeline in the form of the paper's Table 3. The outputs are written as one set (all
// renamed into place at the end), so a failure leaves none of them.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/behavior/events.hpp"
#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/log/io.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "dteach/sim/session.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"
#include "synth_realism.hpp"

namespace dteach::cli {

namespace {

namespace fs = std::filesystem;

struct TeachArgs {
  std::string scenario;
  std::string out_dir;
  std::uint64_t seed = 0;
  CLI::Option* seed_opt = nullptr;
  std::string params_file;
  std::vector<std::string> sets;
  double teach_force = 0.0;
  CLI::Option* teach_force_opt = nullptr;
  double idle_timeout = 0.0;
  CLI::Option* idle_opt = nullptr;
  int median_window = 0;
  CLI::Option* median_opt = nullptr;
  double host_hz = 100.0;
  std::string timeline;
  std::string zero_offset = "none";
  std::string realism;  ///< --realism; empty: the scenario's `realism:` key
  bool force = false;
  std::string compression;  ///< --compression
  bool quiet = false;
  ModelArgs model;
};

void run(const TeachArgs& a) {
  sim::Scenario sc = scenario_with_realism(a.scenario, a.realism);
  if (a.seed_opt->count() > 0) sc.seed = a.seed;
  sim::TeachOptions o;
  const recognizer::ParamSets rs =
      recognizer_param_sets(a.params_file, a.sets, o.teaching.recognizer);
  o.teaching.recognizer = rs.locked;
  if (rs.per_state()) o.teaching.force_free_recognizer = rs.force_free;
  if (a.teach_force_opt->count() > 0) o.teaching.teach_force = a.teach_force;
  if (a.idle_opt->count() > 0) o.teaching.idle_timeout_s = a.idle_timeout;
  if (a.median_opt->count() > 0) o.teaching.median_window = a.median_window;
  o.teaching.offset = zero_offset(a.zero_offset);
  o.host_hz = a.host_hz;
  o.validate(static_cast<int>(sc.initial_q.size()), sc.control_hz);

  const fs::path dir(a.out_dir);
  const fs::path log_out = dir / "log.h5", tl_out = dir / "timeline.csv",
                 traj_out = dir / "trajectory.h5";
  OutputPlan plan(a.force);
  plan.hdf5(hdf5_write_options(a.compression));
  plan.input(a.scenario).input(sim::controller_file(sc)).input(a.params_file);
  plan.inputs(a.model.files()).inputs(realism_files(sc, a.realism));
  plan_session_outputs(plan, dir, {log_out, tl_out, traj_out}, a.timeline);

  const std::optional<model::RobotModel> m = load_model(a.model);
  sim::TeachSummary sum = sim::RunTeach(sc, o, model_ptr(m));
  if (!sum.ok())
    throw Error("teach " + sc.name + ": " + std::string(sim::to_string(sum.status)) + ": " +
                sum.message);
  for (auto& t : sum.trajectories) t.source_file = log_out.string();

  // All outputs as one set: temporaries renamed at the end; an old trajectory.h5 that this run
  // does not replace (no segment taught) is removed, it would not belong to the new log.
  plan.stage_logs(log_out, std::span(&sum.run.log, 1));
  stage_timelines(plan, tl_out, a.timeline, sum.timeline);
  std::string tail = "wrote " + log_out.string() + ", " + tl_out.string();
  if (!sum.trajectories.empty()) {
    plan.stage_with(traj_out, [&](const fs::path& temp) {
      behavior::write_trajectories(temp, sum.trajectories, hdf5_write_options(a.compression));
    });
    tail += ", " + traj_out.string();
  } else {
    plan.remove_stale(traj_out);
    std::error_code ec;
    tail += " (no segment was taught: no trajectory written";
    tail += fs::exists(traj_out, ec) ? ", the old one removed)" : ")";
  }
  plan.commit((a.quiet ? std::string() : behavior::format_table(sum.timeline)) +
              sum.brief_report() + model_line(m) + realism_line(sc, a.realism) +
              zero_offset_line(o.teaching.offset) + tail +
              "\n");
}

}  // namespace

void register_teach(CLI::App& app) {
  auto args = std::make_shared<TeachArgs>();
  CLI::App* cmd = app.add_subcommand("teach",
                                     "Simulated teaching session: Fig. 10 state machine in closed "
                                     "loop; writes log, timeline, trajectory");
  // The variables of --teach-force, --idle-timeout and --median-window are placeholders (the
  // library's values apply unless given): the defaults shown are the library's.
  const behavior::TeachingParams d = sim::TeachOptions::default_teaching();
  cmd->add_option("SCENARIO", args->scenario, "Scenario YAML (docs/simulator.md)")
      ->required()
      ->transform(shipped_file("SCENARIO"))
      ->type_name("");
  add_output_option(*cmd, args->out_dir,
                    "Output directory (log.h5, timeline.csv, trajectory.h5)", "DIR");
  add_compression_option(*cmd, args->compression);
  args->seed_opt = add_seed_option(*cmd, args->seed, "Replaces the scenario's seed");
  add_params_options(*cmd, args->params_file, args->sets, "calibration/panda-sim.yaml, built in");
  args->teach_force_opt =
      cmd->add_option("--teach-force", args->teach_force,
                      "Effective teaching force, ||tau_ext|| [Nm]")
          ->type_name("NM")
          ->default_str(format_shortest(d.teach_force));
  args->idle_opt = cmd->add_option("--idle-timeout", args->idle_timeout,
                                   "Lock after this long without teaching force [s] (0 = off)")
                       ->type_name("S")
                       ->default_str(format_shortest(d.idle_timeout_s));
  args->median_opt =
      cmd->add_option("--median-window", args->median_window, "Median filter window [samples, odd]")
          ->transform(whole_number<int>())
          ->type_name("N")
          ->default_str(std::to_string(d.median_window));
  cmd->add_option("--host-hz", args->host_hz, "Host (behaviour) rate [Hz] (the paper's link)")
      ->type_name("HZ")
      ->capture_default_str();
  add_model_options(*cmd, args->model);
  add_realism_option(*cmd, args->realism, "the scenario's realism: key");
  add_zero_offset_option(*cmd, args->zero_offset);
  cmd->add_option("--timeline", args->timeline, "Also write the timeline here (.csv or .json)")
      ->type_name("FILE");
  cmd->add_flag("--force", args->force, "Overwrite existing outputs");
  cmd->add_flag("--quiet", args->quiet, "Do not print the timeline table");
  cmd->callback([args] { run(*args); });
}

}  // namespace dteach::cli
