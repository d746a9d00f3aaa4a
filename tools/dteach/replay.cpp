// dteach replay (options and defaults: `dteach replay --help`).
//
// Closed loop (libs/sim session.hpp): plays a taught trajectory back on the simulated robot
// through the scenario's disturbances (Fig. 11); writes DIR/log.h5, DIR/timeline.csv and
// DIR/stats.json and prints the Table-3-style timeline and the statistics.
// Open loop (--log, libs/behavior audit.hpp): runs the recognizer and the teaching machine (or,
// with --trajectory, the playback machine) over a recorded session and writes what the
// behaviour would have decided: DIR/decided.h5 (the log with the decided state column),
// DIR/timeline.csv (and, teaching, DIR/trajectory.h5 with the segments it would have saved).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "dteach/behavior/audit.hpp"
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

struct ReplayArgs {
  std::string trajectory;
  std::string trajectory_opt;
  std::string segment;
  std::string scenario;
  std::string rec_log;
  std::string log_name;
  std::string out_dir;
  std::uint64_t seed = 0;
  CLI::Option* seed_opt = nullptr;
  bool via = false;
  int via_points = 2;
  const CLI::Option* via_points_opt = nullptr;
  bool start_at_end = false;
  std::string params_file;
  std::vector<std::string> sets;
  std::vector<double> collision;
  double host_hz = 100.0;
  std::string timeline;
  std::string zero_offset = "none";
  double teach_force = 0.0;
  CLI::Option* teach_force_opt = nullptr;  // the teaching audit only
  bool force = false;
  std::string compression;  ///< --compression
  bool quiet = false;
  ModelArgs model;  // closed loop only
  std::string realism;  // closed loop only: --realism; empty: the scenario's `realism:` key
  LogInputArgs input;  // --log only
};

/// --via-points picks the points of via-point mode: without --via-point it did nothing.
void check_via_points(const ReplayArgs& a) {
  if (a.via_points_opt->count() > 0 && !a.via) {
    throw ConfigError(
        "replay: --via-points picks the points of via-point mode; give --via-point "
        "too, or leave it out");
  }
}

void run_closed(const ReplayArgs& a) {
  check_via_points(a);
  if (a.scenario.empty())
    throw ConfigError("replay " + a.trajectory +
                      ": --scenario FILE is required (or --log REC.h5 for an open-loop audit)");
  const behavior::Trajectory traj = behavior::read_trajectory(a.trajectory, a.segment);
  sim::Scenario sc = scenario_with_realism(a.scenario, a.realism);
  if (a.seed_opt->count() > 0) sc.seed = a.seed;
  sim::ReplayOptions o;
  // Playback never enters force-free: the locked set throughout (docs/behavior.md, T10).
  o.playback.recognizer =
      recognizer_param_sets(a.params_file, a.sets, o.playback.recognizer).locked;
  if (!a.collision.empty()) o.playback.collision_threshold = a.collision;
  if (a.via) o.playback.mode = behavior::PlaybackMode::via_point;
  if (a.teach_force_opt->count() > 0)
    throw ConfigError("replay: --teach-force is for the teaching audit (--log without --trajectory)");
  o.playback.offset = zero_offset(a.zero_offset);
  o.via_points = a.via_points;
  o.start_at_end = a.start_at_end;
  o.host_hz = a.host_hz;
  o.validate(traj.dof(), sc.control_hz);

  const fs::path dir(a.out_dir);
  const fs::path log_out = dir / "log.h5", tl_out = dir / "timeline.csv",
                 st_out = dir / "stats.json";
  OutputPlan plan(a.force);
  plan.hdf5(hdf5_write_options(a.compression));
  plan.input(a.trajectory).input(a.scenario).input(sim::controller_file(sc));
  plan.inputs(a.model.files()).inputs(realism_files(sc, a.realism)).input(a.params_file);
  plan_session_outputs(plan, dir, {log_out, tl_out, st_out}, a.timeline);
  const std::optional<model::RobotModel> m = load_model(a.model);
  const sim::ReplaySummary sum = sim::RunReplay(sc, traj, o, model_ptr(m));
  if (!sum.ok())
    throw Error("replay " + sc.name + ": " + std::string(sim::to_string(sum.status)) + ": " +
                sum.message);
  // One set: all renamed into place at the end.
  plan.stage_logs(log_out, std::span(&sum.run.log, 1));
  stage_timelines(plan, tl_out, a.timeline, sum.timeline);
  plan.stage_text(st_out, sum.stats.json());
  plan.commit((a.quiet ? std::string() : behavior::format_table(sum.timeline)) + "trajectory " +
              a.trajectory + " (" + traj.name + ", " + std::to_string(traj.size()) + " points)\n" +
              sum.brief_report() + model_line(m) + realism_line(sc, a.realism) +
              zero_offset_line(o.playback.offset) + "wrote " +
              log_out.string() + ", " +
              tl_out.string() + ", " + st_out.string() + "\n");
}

void run_audit(const ReplayArgs& a) {
  check_via_points(a);
  if (!a.scenario.empty())
    throw ConfigError("replay --log: --scenario is for the closed loop; drop one of them");
  if (!a.realism.empty())
    throw ConfigError("replay --log: --realism is for the closed loop (a recorded session has "
                      "its own plant)");
  if (a.seed_opt->count() > 0)
    throw ConfigError(
        "replay --log: --seed is for the closed loop (it replaces the scenario's "
        "seed; a recorded session draws nothing); drop it");
  if (!a.model.calibration.empty())
    throw ConfigError(
        "replay --log: --calibration / --urdf are for the closed loop (the audit "
        "uses no robot model); drop them");
  if (!a.model.payload.empty())
    throw ConfigError(
        "replay --log: --payload is for the closed loop (the audit uses no robot model: give the "
        "payload to `dteach estimate` when filling the log's tau_ext)");
  const std::vector<fs::path> paths{a.rec_log};
  const std::vector<log::LogRef> refs = log::list_logs(paths);
  if (refs.empty()) throw InputError("'" + a.rec_log + "' holds no log");
  const log::LogRef* ref = &refs.front();
  if (!a.log_name.empty()) {
    ref = nullptr;
    for (const auto& r : refs) {
      if (r.log == a.log_name) ref = &r;
    }
    if (ref == nullptr)
      throw InputError("file '" + a.rec_log + "': no log named '" + a.log_name + "'");
  } else if (refs.size() > 1) {
    throw InputError("file '" + a.rec_log + "' holds " + std::to_string(refs.size()) +
                     " logs: name one with --log-name");
  }
  const log::ReadOptions read{.allow_nan = false,
                              .columns = column_map(a.input, a.params_file),
                              .bag = bag_options(a.input)};
  check_logs(std::span<const log::LogRef>(ref, 1), read, a.input);
  const log::JointLog lg = log::read_log(*ref, read);
  behavior::AuditOptions o;
  const recognizer::ParamSets rs =
      recognizer_param_sets(a.params_file, a.sets, o.teaching.recognizer);
  o.teaching.recognizer = o.playback.recognizer = rs.locked;
  if (rs.per_state()) o.teaching.force_free_recognizer = rs.force_free;
  if (!a.collision.empty()) o.playback.collision_threshold = a.collision;
  if (a.via) o.playback.mode = behavior::PlaybackMode::via_point;
  o.teaching.offset = o.playback.offset = zero_offset(a.zero_offset);
  if (a.via && a.trajectory_opt.empty()) {
    throw ConfigError(
        "replay --log: --via-point is for the playback audit (--trajectory); the "
        "teaching audit plays nothing back");
  }
  if (a.teach_force_opt->count() > 0) {
    if (!a.trajectory_opt.empty())
      throw ConfigError(
          "replay --log: --teach-force is for the teaching audit; the playback audit "
          "(--trajectory) has no teaching force");
    o.teaching.teach_force = a.teach_force;
  }
  std::optional<behavior::Trajectory> traj;
  if (!a.trajectory_opt.empty()) {
    traj = behavior::read_trajectory(a.trajectory_opt, a.segment);
    if (a.via && a.via_points >= 2) traj = behavior::select_via_points(*traj, a.via_points);
  }
  o.validate(lg.dof());
  const fs::path dir(a.out_dir);
  const fs::path dec_out = dir / "decided.h5", tl_out = dir / "timeline.csv",
                 tr_out = dir / "trajectory.h5";
  OutputPlan plan(a.force);
  plan.hdf5(hdf5_write_options(a.compression));
  plan.logs(paths).input(a.trajectory_opt).input(a.params_file);
  plan_session_outputs(plan, dir, {dec_out, tl_out, tr_out}, a.timeline);
  const behavior::AuditSummary sum = behavior::Audit(lg, o, traj ? &*traj : nullptr);
  plan.stage_logs(dec_out, std::span(&sum.decided, 1));
  stage_timelines(plan, tl_out, a.timeline, sum.timeline);
  std::string tail = "wrote " + dec_out.string() + ", " + tl_out.string();
  if (!sum.trajectories.empty()) {
    plan.stage_with(tr_out, [&](const fs::path& temp) {
      behavior::write_trajectories(temp, sum.trajectories, hdf5_write_options(a.compression));
    });
    tail += ", " + tr_out.string();
  } else {
    plan.remove_stale(tr_out);  // an old one would not belong to the new decisions
  }
  plan.commit((a.quiet ? std::string() : behavior::format_table(sum.timeline)) +
              ref->file.string() + " / " + ref->log + ": " + sum.brief_report() +
              zero_offset_line(o.teaching.offset) + tail + "\n");
}

}  // namespace

void register_replay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  CLI::App* cmd = app.add_subcommand("replay",
                                     "Play a taught trajectory back in the simulator (Fig. 11), or "
                                     "audit a recorded session (--log)");
  cmd->add_option("TRAJECTORY", args->trajectory,
                  "Trajectory file written by dteach teach (closed loop)")
      ->type_name("");
  cmd->add_option("--scenario", args->scenario,
                  "Scenario YAML with the disturbances (closed loop)")
      ->transform(shipped_file("--scenario"))
      ->type_name("FILE");
  cmd->add_option("--log", args->rec_log,
                  "Recorded log to audit open loop (" + std::string(kLogFormats) + ")")
      ->type_name("FILE");
  cmd->add_option("--log-name", args->log_name, "Which log of the --log file")->type_name("NAME");
  cmd->add_option("--trajectory", args->trajectory_opt,
                  "Open loop: audit as a playback of this trajectory")
      ->type_name("FILE");
  cmd->add_option("--segment", args->segment,
                  "Trajectory segment (HDF5 group; default: the last)")
      ->type_name("NAME");
  add_output_option(*cmd, args->out_dir,
                    "Output directory (log.h5, timeline.csv, stats.json; open loop: decided.h5, "
                    "timeline.csv, trajectory.h5)",
                    "DIR");
  add_compression_option(*cmd, args->compression);
  args->seed_opt = add_seed_option(*cmd, args->seed, "Replaces the scenario's seed");
  cmd->add_flag("--via-point", args->via,
                "Via-point mode: spline through the points instead of tracking");
  args->via_points_opt =
      cmd->add_option("--via-points", args->via_points,
                      "Via-point mode: use this many points (2: start and end, the paper's "
                      "single-point positioning; 0: all)")
          ->transform(whole_number<int>())
          ->type_name("N")
          ->capture_default_str();
  cmd->add_flag("--start-at-end", args->start_at_end,
                "Start at the trajectory's last point (as the paper's replay)");
  add_params_options(*cmd, args->params_file, args->sets, "calibration/panda-sim.yaml, built in");
  std::string thresholds;
  for (double t : sim::ReplayOptions::default_playback().collision_threshold) {
    thresholds += (thresholds.empty() ? "" : ",") + format_shortest(t);
  }
  cmd->add_option("--collision-threshold", args->collision,
                  "|tau_ext_i| collision thresholds [Nm], one per joint, comma-separated")
      ->delimiter(',')
      ->type_name("NM")
      ->default_str(thresholds);
  cmd->add_option("--host-hz", args->host_hz, "Host (behaviour) rate [Hz]")
      ->type_name("HZ")
      ->capture_default_str();
  add_model_options(*cmd, args->model);
  add_realism_option(*cmd, args->realism, "the scenario's realism: key (closed loop only)");
  add_log_input_options(*cmd, args->input);
  add_zero_offset_option(*cmd, args->zero_offset);
  args->teach_force_opt =
      cmd->add_option("--teach-force", args->teach_force,
                      "Teaching audit (--log): effective teaching force, ||tau_ext|| [Nm]; above "
                      "the log's at-rest ||tau_ext||")
          ->type_name("NM")
          ->default_str(format_shortest(behavior::default_teaching_params().teach_force));
  cmd->add_option("--timeline", args->timeline, "Also write the timeline here (.csv or .json)")
      ->type_name("FILE");
  cmd->add_flag("--force", args->force, "Overwrite existing outputs");
  cmd->add_flag("--quiet", args->quiet, "Do not print the timeline table");
  cmd->callback([args] {
    if (!args->rec_log.empty()) {
      if (!args->trajectory.empty()) {
        throw ConfigError(
            "replay: give a trajectory (closed loop) or --log (open loop), not both; use "
            "--trajectory with --log");
      }
      run_audit(*args);
    } else {
      if (args->trajectory.empty())
        throw ConfigError(
            "replay: give a trajectory file (closed loop) or --log REC.h5 (open loop)");
      if (!args->trajectory_opt.empty())
        throw ConfigError("replay: --trajectory is for --log; give the trajectory as the argument");
      run_closed(*args);
    }
  });
}

}  // namespace dteach::cli
