// dteach synth excitation (options and defaults: `dteach synth excitation --help`).
//
// A Fourier-series excitation for identification, designed for a low regressor condition number
// inside the model's limits (default: the built-in Panda), and the simulated closed-loop log of the
// model following it (the link log and its motor log; libs/tuning excitation.hpp,
// docs/identification.md).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "dteach/core/error.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/identification/excitation.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

struct ExcitationArgs {
  identification::ExcitationOptions options;
  ModelArgs model;
  std::string output;
  bool force = false;
  std::string compression;  ///< --compression
  bool full_report = false;
};

void run_excitation(const ExcitationArgs& args) {
  args.options.validate();
  const std::filesystem::path out(args.output);
  const LogTarget kind =
      log_target(out, {LogTarget::hdf5}, "; it holds the link log and its motor log");
  OutputPlan plan(args.force);
  plan.hdf5(hdf5_write_options(args.compression));
  plan.inputs(args.model.files()).log(out, kind);
  std::optional<model::RobotModel> m = load_model(args.model);
  const std::string model_note = model_line(m);
  if (!m) m = model::RobotModel::panda();
  const identification::ExcitationSummary s = identification::DesignExcitation(args.options, *m);
  plan.stage_logs(out, s.logs);
  plan.commit((args.full_report ? s.full_report() : s.brief_report() + "\n") + model_note +
              "wrote " + out.string() + " (logs '" + s.logs[0].meta.name + "', '" +
              s.logs[1].meta.name + "')\n");
}

}  // namespace

void register_synth_excitation(CLI::App& synth) {
  auto args = std::make_shared<ExcitationArgs>();
  identification::ExcitationOptions& o = args->options;
  CLI::App* sub = synth.add_subcommand(
      "excitation",
      "Excitation trajectory for identification (Fourier series, low regressor condition number, "
      "within the limits) and the simulated log of the model (default: the built-in Panda) "
      "following it, then taps");
  add_seed_option(*sub, o.seed, "Random seed of the design and the sensor noise")->required();
  add_output_option(*sub, args->output, "Output: OUT.h5 / OUT.hdf5");
  add_compression_option(*sub, args->compression);
  sub->add_option("--duration", o.duration_s, "Length of the motion [s]")
      ->type_name("S")
      ->capture_default_str();
  sub->add_option("--base-frequency", o.base_frequency_hz, "Fourier base frequency f0 [Hz]")
      ->type_name("HZ")
      ->capture_default_str();
  sub->add_option("--harmonics", o.harmonics, "Harmonics per joint")
      ->transform(whole_number<int>())
      ->type_name("N")
      ->capture_default_str();
  sub->add_option("--rate", o.log_rate_hz, "Log rate [Hz] (divides 1000)")
      ->type_name("HZ")
      ->capture_default_str();
  sub->add_option("--taps", o.taps, "Taps on the held arm after the motion (elasticity)")
      ->transform(whole_number<int>())
      ->type_name("N")
      ->capture_default_str();
  sub->add_option("--noise-scale", o.noise_scale, "Torque-sensor noise x the calibration's")
      ->type_name("X")
      ->capture_default_str();
  sub->add_option("--name", o.name, "Log name (the motor log is NAME_motor)")
      ->type_name("NAME")
      ->capture_default_str();
  add_model_options(*sub, args->model);
  sub->add_flag("--force", args->force, "Overwrite an existing output file");
  sub->add_flag("--full-report", args->full_report, "Print the Fourier coefficients");
  sub->callback([args] { run_excitation(*args); });
}

}  // namespace dteach::cli
