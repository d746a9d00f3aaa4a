#pragma once
/// Each subcommand file defines one register_* function that adds its CLI11 subcommand.
/// A callback reports failures by throwing dteach::Error (printed by main as one line, exit 2)
/// or by calling exit_with(code) for a deliberate non-zero exit (e.g. a failed score threshold).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dteach/behavior/events.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/progress.hpp"
#include "dteach/core/random.hpp"
#include "dteach/log/columns.hpp"
#include "dteach/log/io.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/param_sets.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::cli {

/// The log formats every command that reads logs takes, as their help names them.
inline constexpr std::string_view kLogFormats =
    ".h5, .hdf5, .csv, .csv.gz, .mcap, .db3, rosbag2 bags";

/// Writes `text` to standard output and flushes; IoError when that fails (a closed pipe, a
/// full disk), so a report is never silently lost. Commands write it before they commit their
/// file outputs (OutputSet), so a failed report leaves no file behind either.
void write_stdout(std::string_view text);
/// Same on `stream` (stdout or stderr).
void write_stream(std::FILE* stream, std::string_view text);

// The options several subcommands share have one spelling, one metavar and one meaning each
// (FILE: a file read; -o FILE / DIR: what is written; FILE|-: a file or standard output; N: a
// count; S, HZ, NM: a number in that unit; X: another number; NAME, LINK: names), checked by
// tests/tools/help_test.cpp for every subcommand. A default value is shown by CLI11 after the
// metavar (`--duration S=20`: capture_default_str, or default_str with the library's value
// where the variable is a placeholder); a description says "default: ..." only for what an absent
// option means when that is not a value ("default: the paper's Table 2").

/// Check of a whole-number option into [min, max]: decimal digits, a '-' before them only when
/// min < 0, and rewritten without leading zeros. CLI11 2.1 reads integers with strtoll base 0:
/// "010" became 8 and "0x10" 16, a seed past 2^64 - 1 was clamped to it and -1 wrapped to it.
/// Its message names the value and what was expected; CLI11 adds the option.
[[nodiscard]] CLI::Validator whole_number(std::int64_t min, std::uint64_t max);
/// whole_number() over the range of T.
template <class T>
[[nodiscard]] CLI::Validator whole_number() {
  return whole_number(static_cast<std::int64_t>(std::numeric_limits<T>::min()),
                      static_cast<std::uint64_t>(std::numeric_limits<T>::max()));
}
/// A finite number > 0 (CLI::PositiveNumber's message prints DBL_MAX in full).
[[nodiscard]] CLI::Validator positive_number();
/// Refuses an empty value ("--count ''" or "--count=") of every option of `app` and its
/// subcommands that takes one: CLI11 would read a number's as 0 and take an empty file name,
/// log name or payload as none given. Call once every subcommand is registered.
void refuse_empty_values(CLI::App& app);
/// Check that a file to read exists ("File does not exist: X"), without CLI11's ":FILE" on the
/// metavar.
[[nodiscard]] CLI::Validator input_file();
/// Same for a file or a directory.
[[nodiscard]] CLI::Validator input_path();

/// The directory of the shipped data (calibration/, datasets/scenarios/): <prefix>/share/dteach
/// beside an installed binary (<prefix>/bin/dteach, so the prefix may move), else the source tree
/// the binary was built from (a build tree); empty when neither holds calibration/.
[[nodiscard]] const std::filesystem::path& data_dir();
/// A transform for an option that names a shipped file: a relative name that does not exist
/// where it is given but does under data_dir() ("calibration/paper-dcra.yaml" from any working
/// directory) becomes that file, with a note on stderr naming it and `option`. Anything else is
/// left as it is, for the option's own check to judge.
[[nodiscard]] CLI::Validator shipped_file(const std::string& option);

/// `-o,--output METAVAR` (required): what the command writes, FILE, DIR or FILE|DIR/.
template <class T>
CLI::Option* add_output_option(CLI::App& cmd, T& target, const std::string& help,
                               const char* metavar = "FILE") {
  return cmd.add_option("-o,--output", target, help)->required()->type_name(metavar);
}
/// `--json FILE|-`: a JSON document to a file or ('-') to standard output.
CLI::Option* add_json_option(CLI::App& cmd, std::string& target, const std::string& help);
/// `--params FILE` (recognizer parameters; `defaults` says which without it) and `--set
/// KEY=VALUE` (overrides, in order), as recognizer_params() reads them.
void add_params_options(CLI::App& cmd, std::string& file, std::vector<std::string>& sets,
                        const std::string& defaults);
/// `--seed N`: checked by whole_number().
CLI::Option* add_seed_option(CLI::App& cmd, std::uint64_t& seed, const std::string& help);

/// Adds `--compression none|deflate[:LEVEL]|lz4|zstd` (how HDF5 outputs are compressed) to `cmd`
/// into `text`; hdf5_write_options() turns it into the writer's options.
CLI::Option* add_compression_option(CLI::App& cmd, std::string& text);
/// The HDF5 writer options `--compression` names: ConfigError naming the option, also for a plugin
/// filter (lz4, zstd) this HDF5 library cannot load.
[[nodiscard]] log::Hdf5WriteOptions hdf5_write_options(const std::string& text);

/// Adds `--threads N|auto` to `cmd` into `text`; thread_count() turns it into a count.
CLI::Option* add_threads_option(CLI::App& cmd, std::string& text, const std::string& help);
/// The count `--threads` names: `auto` = the machine's hardware threads, else N >= 1 (checked
/// by the option's validator; ConfigError otherwise).
[[nodiscard]] int thread_count(const std::string& text);
/// "LO,HI" of a range option: two finite numbers (their order and bounds are for the options'
/// validate()). ConfigError "<command> <option>: '<text>': expected LO,HI (two finite numbers,
/// e.g. <example>)" otherwise.
[[nodiscard]] std::pair<double, double> parse_lo_hi(const std::string& command,
                                                    const std::string& option,
                                                    const std::string& text,
                                                    const std::string& example);
/// A "LO,HI" range option (add_range_option()): the text typed and whether it was given.
struct RangeOption {
  std::string text;
  CLI::Option* option = nullptr;
  /// When the option was given, `target` = its range (parse_lo_hi()): a bad value, an empty one
  /// too (`--x=` or `--x ''`: a mistake, not "the default"), is refused naming `command`, the
  /// option and `example`. When not given, `target` keeps its default.
  void apply(const std::string& command, const std::string& example, Range& target) const;
};
/// Adds `flag` to `cmd` read into `into`, shown as `LO,HI` with `def` as its default.
CLI::Option* add_range_option(CLI::App& cmd, const std::string& flag, RangeOption& into,
                              const Range& def, const std::string& what);
/// "LO,HI" of a range (anything with lo and hi), as the range options show and take it.
template <typename R>
[[nodiscard]] std::string format_range(const R& r) {
  return format_shortest(r.lo) + "," + format_shortest(r.hi);
}

/// A progress callback for a long job (libs' dteach::Progress): a one-line bar with the
/// percentage, the elapsed time and an ETA, redrawn in place on stderr, when stderr is a terminal
/// or `forced` (--progress); otherwise empty, so the library reports nothing. Never on stdout or
/// in a file: every output is the same with or without it. `unit` names what the job counts.
[[nodiscard]] Progress progress_bar(bool forced, std::string unit);
/// Adds the `--progress` flag (progress_bar's `forced`) to `cmd`.
CLI::Option* add_progress_flag(CLI::App& cmd, bool& flag);

/// Recognizer parameters from `--params FILE` (when not empty, else `base`) with the `--set
/// key=value` overrides applied in order; not validated (the library validates for the dof).
[[nodiscard]] recognizer::Params recognizer_params(const std::string& params_file,
                                                   const std::vector<std::string>& sets,
                                                   recognizer::Params base = {});
/// Per-state sets (param_sets.hpp) from `--params FILE`'s `recognizer:` map and its `locked:` /
/// `force_free:` sections (when not empty, else `base` for both), each `--set` applied to both
/// sets; advisories as recognizer_params (the force-free set's prefixed, when the sets differ).
[[nodiscard]] recognizer::ParamSets recognizer_param_sets(const std::string& params_file,
                                                          const std::vector<std::string>& sets,
                                                          const recognizer::Params& base = {});
/// The one stderr note of a run with per-state sets over logs without a state channel: `count`
/// of `total` logs, `first` naming the first of them.
void note_locked_only(std::size_t count, std::size_t total, const std::string& first);

/// The robot-model options (`--urdf`, `--calibration`, `--base-link`, `--tip-link`), with the
/// meaning `dteach estimate` gives them. None given: the library's embedded Panda.
struct ModelArgs {
  std::string urdf;         ///< robot URDF; empty = the embedded calibration/panda.urdf
  std::string calibration;  ///< calibration YAML whose `model:` section is used
  std::string base_link = "panda_link0";  ///< chain base link in `urdf`
  std::string tip_link = "panda_link8";   ///< chain tip link in `urdf`
  /// `--payload`: m,x,y,z (a point mass [kg] at [m] in the flange frame), a preset name
  /// (model::payload_presets()) or a payload file; empty = the calibration's (none for the Panda)
  std::string payload;
  /// The files given (inputs an output must not replace).
  [[nodiscard]] std::vector<std::filesystem::path> files() const {
    std::vector<std::filesystem::path> f;
    for (const std::string* s : {&urdf, &calibration}) {
      if (!s->empty()) f.emplace_back(*s);
    }
    if (!payload.empty() && !model::payload_preset(payload) &&
        payload.find(',') == std::string::npos) {
      f.emplace_back(payload);
    }
    return f;
  }
};

/// Adds the robot-model options to `cmd`: --calibration FILE alone applies that calibration's
/// `model:` section (joints and link overrides) to the embedded Panda URDF; --urdf FILE (needs
/// --calibration) uses that URDF, --base-link / --tip-link (need --urdf) pick its chain;
/// --payload M,X,Y,Z|PRESET|FILE puts a load on the flange (alone: on the built-in Panda).
void add_model_options(CLI::App& cmd, ModelArgs& args);

/// `--zero-offset none|start|standstill` (the standstill offset removal of tau_ext before the
/// recognizer, docs/recognizer.md) into `mode`.
CLI::Option* add_zero_offset_option(CLI::App& cmd, std::string& mode);
/// The offset-removal parameters of `--zero-offset` (the library's defaults with that mode).
[[nodiscard]] recognizer::OffsetParams zero_offset(const std::string& mode);
/// One output line naming the offset removal ("offset removal: standstill\n"), empty for none.
[[nodiscard]] std::string zero_offset_line(const recognizer::OffsetParams& p);
/// The chain options alone (--urdf FILE, --base-link / --tip-link, which need --urdf), for a
/// command whose calibration comes from an option of its own (`identify --init`): `args.urdf`,
/// `base_link` and `tip_link` are set, `args.calibration` is left to the command.
void add_urdf_options(CLI::App& cmd, ModelArgs& args);

/// The model the options name, or nullopt when none was given (callers pass nullptr to the
/// library, which then uses the embedded Panda, so default outputs stay as they were). The
/// calibration's `source` is prefixed with the file names, so that logs simulated with it
/// record them (libs/sim `sim_model` metadata). InputError / ConfigError naming the file and the
/// key (a bad value, a joint that does not match the URDF's, ...).
[[nodiscard]] std::optional<model::RobotModel> load_model(const ModelArgs& args);

/// `load_model`'s result as the library's optional model argument (nullptr = embedded Panda).
[[nodiscard]] inline const model::RobotModel* model_ptr(const std::optional<model::RobotModel>& m) {
  return m ? &*m : nullptr;
}

/// One output line naming the model ("robot model: <source>\n"), empty for the default.
[[nodiscard]] std::string model_line(const std::optional<model::RobotModel>& m);

class OutputPlan;  // output_plan.hpp

/// The outputs of teach and replay: DIR (OutputPlan::directory: refused when it is a file) with
/// `files` in it, then --timeline OUT when given (ConfigError unless it is a .csv or .json file).
void plan_session_outputs(OutputPlan& plan, const std::filesystem::path& dir,
                          std::initializer_list<std::filesystem::path> files,
                          const std::string& timeline);
/// Stages the timeline as `file` (DIR/timeline.csv) and, when given, as --timeline `also`.
void stage_timelines(OutputPlan& plan, const std::filesystem::path& file, const std::string& also,
                     std::span<const behavior::Event> timeline);

/// How a command reads logs in other layouts and checks them (docs/formats.md "Column maps",
/// "Sanity checks"): `--columns PRESET|FILE`, `--no-sanity`.
struct LogInputArgs {
  std::string columns;     ///< a preset name or a column-map file; empty = none
  bool no_sanity = false;  ///< skip the sanity checks
  std::string topic;       ///< ROS 2 bags: `--topic`; empty = the default choice
  std::string time = "header";  ///< ROS 2 bags: `--time header|receive`
  /// The map file, when `columns` names a file (an input an output must not replace).
  [[nodiscard]] std::vector<std::filesystem::path> files() const;
};
void add_log_input_options(CLI::App& cmd, LogInputArgs& args);
/// The column map of `--columns`, else of the `columns:` section of `params_file` (a
/// calibration), else null (dteach's own layout). InputError naming the map or the file.
[[nodiscard]] std::shared_ptr<const log::ColumnMap> column_map(const LogInputArgs& args,
                                                               const std::string& params_file = {});
/// The ROS 2 bag options of `--topic` / `--time`, with the joint names (and robot name) of `model`
/// when given, else the Panda's (docs/formats.md "ROS 2 bags").
[[nodiscard]] log::BagOptions bag_options(const LogInputArgs& args,
                                          const model::RobotModel* model = nullptr);
/// InputError naming the file and the log of the first of `refs` without `channel`: checked on
/// the files, before a library that works on logs in memory (and knows no file) finds it.
void require_channel(std::span<const log::LogRef> refs, const log::ReadOptions& read,
                     log::Channel channel, const std::string& why);
/// The sanity checks of every log (unless --no-sanity): warnings to stderr, the first error as
/// InputError (exit 2). Limits from `model` when given, else from the built-in Panda for logs
/// that name robot `panda`. `warn_only`: errors are printed as such and the command goes on
/// (inspect, which is for looking at a log). `threads` > 1 checks logs on that many threads; the
/// messages and the error are the same as on one.
void check_logs(std::span<const log::LogRef> refs, const log::ReadOptions& read,
                const LogInputArgs& args, const model::RobotModel* model = nullptr,
                bool warn_only = false, int threads = 1);

/// Thrown by a subcommand to exit with `code` after printing nothing more.
struct Exit {
  int code;
};

void register_inspect(CLI::App& app);
void register_convert(CLI::App& app);
void register_recognize(CLI::App& app);
void register_score(CLI::App& app);
void register_synth(CLI::App& app);
void register_estimate(CLI::App& app);
void register_teach(CLI::App& app);
void register_replay(CLI::App& app);
void register_tune(CLI::App& app);
void register_identify(CLI::App& app);
void register_report(CLI::App& app);
/// `dteach synth dataset` and `dteach synth excitation`, added under the `synth` subcommand.
void register_synth_dataset(CLI::App& synth);
void register_synth_excitation(CLI::App& synth);

}  // namespace dteach::cli
