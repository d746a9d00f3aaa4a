// Helpers shared by the subcommand files (declared in subcommands.hpp).
#include <algorithm>
#include <cstdio>
#include <thread>

#include "dteach/core/error.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/params_io.hpp"
#include "output_plan.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

void write_stream(std::FILE* stream, std::string_view text) {
  if (std::fwrite(text.data(), 1, text.size(), stream) != text.size() || std::fflush(stream) != 0) {
    throw IoError(stream == stderr ? "cannot write to standard error"
                                   : "cannot write to standard output");
  }
}

void write_stdout(std::string_view text) { write_stream(stdout, text); }

namespace {
bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) { return c >= '0' && c <= '9'; });
}
}  // namespace

CLI::Validator unsigned_integer() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        if (all_digits(s)) return {};
        return "'" + s + "' is not an unsigned integer (digits only, 0 or more)";
      },
      "UINT");
}

CLI::Option* add_threads_option(CLI::App& cmd, std::string& text, const std::string& help) {
  return cmd
      .add_option("--threads", text, help)
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == "auto") return {};
            if (all_digits(s) && s.size() <= 4 && std::stoi(s) >= 1) return {};
            return "'" + s + "': expected a thread count >= 1 or 'auto'";
          },
          "N|auto"))
      ->type_name("N|auto");
}

int thread_count(const std::string& text) {
  if (text.empty() || text == "auto") {
    return static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  }
  if (!all_digits(text) || text.size() > 4 || std::stoi(text) < 1) {
    throw ConfigError("--threads '" + text + "': expected a thread count >= 1 or 'auto'");
  }
  return std::stoi(text);
}

recognizer::Params recognizer_params(const std::string& params_file,
                                     const std::vector<std::string>& sets,
                                     recognizer::Params base) {
  if (!params_file.empty()) base = recognizer::load_params(params_file);
  for (const auto& s : sets) recognizer::set_param(base, s);
  for (const std::string& w : recognizer::advisories(base)) {
    std::fprintf(stderr, "dteach: warning: %s\n", w.c_str());
  }
  return base;
}

void add_model_options(CLI::App& cmd, ModelArgs& args) {
  CLI::Option* urdf =
      cmd.add_option("--urdf", args.urdf,
                     "Robot URDF (default: the built-in Panda model); needs --calibration")
          ->check(CLI::ExistingFile)
          ->type_name("FILE");
  CLI::Option* calib =
      cmd.add_option("--calibration", args.calibration,
                     "Calibration YAML whose model: section (joints, link inertial overrides, e.g. "
                     "from dteach identify) is the robot model; alone: on the built-in Panda URDF")
          ->check(CLI::ExistingFile)
          ->type_name("FILE");
  urdf->needs(calib);
  cmd.add_option("--base-link", args.base_link, "Chain base link in --urdf")
      ->capture_default_str()
      ->needs(urdf);
  cmd.add_option("--tip-link", args.tip_link, "Chain tip link in --urdf")
      ->capture_default_str()
      ->needs(urdf);
}

std::optional<model::RobotModel> load_model(const ModelArgs& args) {
  if (args.calibration.empty()) {
    // CLI11's needs() already refuses this; the check keeps the function safe on its own.
    if (!args.urdf.empty()) {
      throw ConfigError("--urdf '" + args.urdf +
                        "': needs --calibration FILE (a URDF carries no joint calibration)");
    }
    return std::nullopt;
  }
  const std::string origin = "file '" + args.calibration + "'";
  model::RobotModel m = args.urdf.empty()
                            ? model::RobotModel::panda().with_calibration(
                                  model::load_calibration(args.calibration), origin)
                            : model::RobotModel::from_files(args.urdf, args.calibration,
                                                            args.base_link, args.tip_link);
  // Provenance for the logs simulated with it (libs/sim records the calibration's source).
  model::Calibration c = m.calibration();
  const std::string on = args.urdf.empty()
                             ? "the built-in calibration/panda.urdf"
                             : args.urdf + " (" + args.base_link + " -> " + args.tip_link + ")";
  c.source = args.calibration + " on " + on + (c.source.empty() ? "" : "; " + c.source);
  return m.with_calibration(std::move(c), origin);
}

std::string model_line(const std::optional<model::RobotModel>& m) {
  return m ? "robot model: " + m->calibration().source + "\n" : std::string();
}

void plan_session_outputs(OutputPlan& plan, const std::filesystem::path& dir,
                          std::initializer_list<std::filesystem::path> files,
                          const std::string& timeline) {
  plan.directory(dir);
  for (const std::filesystem::path& f : files) plan.output(f);
  if (timeline.empty()) return;
  plan.output(timeline, "--timeline");
  const std::string e = lower_extension(timeline);
  if (e != ".csv" && e != ".json")
    throw ConfigError("--timeline '" + timeline + "': name a .csv or a .json file");
}

void stage_timelines(OutputPlan& plan, const std::filesystem::path& file, const std::string& also,
                     std::span<const behavior::Event> timeline) {
  plan.stage_text(file, behavior::timeline_text(file, timeline));
  if (!also.empty()) plan.stage_text(also, behavior::timeline_text(also, timeline));
}

}  // namespace dteach::cli
