// `--realism` for the commands that simulate (synth_realism.hpp).
#include "synth_realism.hpp"

#include <system_error>

#include "dteach/core/error.hpp"
#include "subcommands.hpp"

namespace dteach::cli {

namespace {

bool builtin(const std::string& v) { return v == "none" || v == "panda"; }

}  // namespace

CLI::Option* add_realism_option(CLI::App& cmd, std::string& value, const std::string& absent) {
  CLI::Option* o =
      cmd.add_option("--realism", value,
                     "Realistic simulation: none (the clean simulator), panda (the shipped "
                     "profile, calibration/realism/panda.yaml: model error, tau_ext offsets and "
                     "drift, a low-passed estimate, encoder quantization) or a profile FILE "
                     "(relative to the working directory, else to the shipped data; "
                     "docs/simulator.md)" +
                         (absent.empty() ? std::string() : "; default: " + absent))
          ->transform(shipped_file("--realism"))
          ->type_name("none|panda|FILE");
  if (absent.empty()) o->capture_default_str();
  return o;
}

sim::RealismProfile realism_profile(const std::string& value) {
  if (!builtin(value)) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(value, ec)) {
      throw ConfigError("--realism '" + value +
                        "': no such file (looked up in the working directory, then in the "
                        "shipped data; the built-in profiles are none and panda)");
    }
  }
  return sim::load_realism(value);
}

std::vector<std::filesystem::path> realism_files(const std::string& value) {
  if (value.empty() || builtin(value)) return {};
  return {std::filesystem::path(value)};
}

std::vector<std::filesystem::path> realism_files(const sim::Scenario& sc, const std::string& value) {
  if (!value.empty()) return realism_files(value);
  if (sc.realism_path.empty()) return {};
  return {sc.realism_path};
}

sim::Scenario scenario_with_realism(const std::filesystem::path& file, const std::string& value) {
  if (value.empty()) return sim::load_scenario(file);
  return sim::load_scenario(file, value, realism_profile(value));
}

std::string realism_line(const sim::Scenario& sc, const std::string& value) {
  if (value.empty()) return {};
  return "realism: " + (sc.realism_profile ? sc.realism_profile->name : value) +
         " (--realism, replacing the scenario's realism: key)\n";
}

}  // namespace dteach::cli
