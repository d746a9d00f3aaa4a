// Helpers shared by the subcommand files (declared in subcommands.hpp).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <thread>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/core/text_file.hpp"
#include "dteach/core/yaml.hpp"
#include "dteach/log/sanity.hpp"
#include "dteach/model/load.hpp"
#include "dteach/model/model.hpp"
#include "dteach/recognizer/param_sets.hpp"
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

CLI::Validator whole_number(std::int64_t min, std::uint64_t max) {
  return CLI::Validator(
      [min, max](std::string& s) -> std::string {
        const bool negative = !s.empty() && s[0] == '-';
        const std::string digits = s.substr(negative ? 1 : 0);
        if (!all_digits(digits) || (negative && min >= 0)) {
          return "'" + s + "' is not " +
                 (min >= 0 ? std::string("an unsigned integer (decimal digits, 0 or more)")
                           : std::string("an integer (decimal digits, a '-' before them allowed)"));
        }
        // The magnitude, saturating: anything past 2^64 - 1 is out of every range.
        std::uint64_t mag = 0;
        const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), mag);
        const bool big = ec != std::errc() || ptr != digits.data() + digits.size();
        const auto lowest = static_cast<std::uint64_t>(-(min + 1)) + 1;  // |min|, without overflow
        if (big || (negative ? (min >= 0 || mag > lowest) : mag > max)) {
          return "'" + s + "' is out of range (" + (min >= 0 ? "0" : std::to_string(min)) + " to " +
                 std::to_string(max) + ")";
        }
        // Decimal with no leading zero, as CLI11 reads it (it takes "010" as octal 8).
        s = (negative && mag != 0 ? "-" : "") + std::to_string(mag);
        return {};
      },
      "");
}

void refuse_empty_values(CLI::App& app) {
  // The type names dteach gives number options, and CLI11's own for those given none: CLI11 reads
  // an empty one as 0, so its refusal says what was expected.
  static const std::set<std::string> kNumbers = {"N",   "X",    "S",     "HZ",     "NM",     "K",
                                                 "INT", "UINT", "FLOAT", "NUMBER", "PER_MIN"};
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_items_expected_min() == 0) continue;  // a flag: "--force=" is the flag
    // The type name as --help shows it, less the validators' descriptions CLI11 appends after a
    // colon: a name ("S:POSITIVE") or a set of choices ("TEXT:{none,huber}", kept in `choices`).
    // A colon inside a name ("deflate[:LEVEL]") stays.
    std::string type = opt->get_type_name();
    std::string choices;
    for (std::size_t c = type.rfind(':'); c != std::string::npos; c = type.rfind(':')) {
      const std::string tail = type.substr(c + 1);
      const bool set = tail.size() >= 2 && tail.front() == '{' && tail.back() == '}';
      if (!set && (tail.empty() ||
                   tail.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZ_") != std::string::npos))
        break;
      if (set) choices = tail;
      type.erase(c);
    }
    // A range's own reading refuses "" in its words, with an example (parse_lo_hi; tune's
    // --dip-range and --s-range).
    if (type == "LO,HI") continue;
    std::string why = "an empty value";
    if (kNumbers.count(type) != 0) {
      why += " is not a number";
    } else if (!type.empty() && type != "TEXT") {
      why += "; expected " + type;
    } else if (!choices.empty()) {
      why += "; expected one of " + choices;
    }
    // Ahead of the option's own checks and transforms, which would read "" as a file name or a
    // mode and say so in their words (or take it as "none").
    opt->transform(
        CLI::Validator([why](std::string& s) { return s.empty() ? why : std::string(); }, ""));
  }
  for (CLI::App* sub : app.get_subcommands({})) refuse_empty_values(*sub);
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        double v = 0.0;
        const char* end = s.data() + s.size();
        const auto [ptr, ec] = std::from_chars(s.data(), end, v);
        if (s.empty() || ec != std::errc() || ptr != end || !std::isfinite(v) || !(v > 0.0))
          return "'" + s + "' is not a positive number";
        return {};
      },
      "");
}

CLI::Validator input_file() {
  CLI::Validator v = CLI::ExistingFile;
  v.description("");
  return v;
}

CLI::Validator input_path() {
  CLI::Validator v = CLI::ExistingPath;
  v.description("");
  return v;
}

const std::filesystem::path& data_dir() {
  namespace fs = std::filesystem;
  static const fs::path dir = [] {
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const fs::path installed = (exe.parent_path() / DTEACH_DATA_FROM_BINDIR).lexically_normal();
      if (fs::is_directory(installed / "calibration", ec)) return installed;
    }
    const fs::path source = DTEACH_SOURCE_DIR;
    if (fs::is_directory(source / "calibration", ec)) return source;
    return fs::path();
  }();
  return dir;
}

CLI::Validator shipped_file(const std::string& option) {
  namespace fs = std::filesystem;
  return CLI::Validator(
      [option](std::string& s) -> std::string {
        std::error_code ec;
        const fs::path given(s);
        if (s.empty() || given.is_absolute() || fs::exists(given, ec) || data_dir().empty()) {
          return {};
        }
        const fs::path shipped = data_dir() / given;
        if (fs::is_regular_file(shipped, ec)) {
          std::fprintf(stderr,
                       "dteach: note: %s %s: not in the working directory; using the shipped %s\n",
                       option.c_str(), s.c_str(), shipped.c_str());
          s = shipped.string();
        }
        return {};
      },
      "");
}

CLI::Option* add_json_option(CLI::App& cmd, std::string& target, const std::string& help) {
  return cmd.add_option("--json", target, help)->type_name("FILE|-");
}

void add_params_options(CLI::App& cmd, std::string& file, std::vector<std::string>& sets,
                        const std::string& defaults) {
  cmd.add_option("--params", file,
                 "Recognizer calibration YAML (recognizer: map; default: " + defaults + ")")
      ->transform(shipped_file("--params"))
      ->check(input_file())
      ->type_name("FILE");
  cmd.add_option("--set", sets,
                 "Override one recognizer parameter, e.g. --set a=0.95 --set c1=8,8,4,4,2,2,1")
      ->type_name("KEY=VALUE");
}

CLI::Option* add_seed_option(CLI::App& cmd, std::uint64_t& seed, const std::string& help) {
  return cmd.add_option("--seed", seed, help)
      ->transform(whole_number<std::uint64_t>())
      ->type_name("N");
}

CLI::Option* add_compression_option(CLI::App& cmd, std::string& text) {
  text = log::hdf5_compression_name(log::Hdf5WriteOptions{});
  return cmd
      .add_option("--compression", text,
                  "Compression of HDF5 outputs: shuffle + deflate (gzip, readable by any HDF5 "
                  "reader), none, or the lz4 / zstd filter plugins (which every reader then "
                  "needs)")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            const bool level = s.size() == 9 && s.rfind("deflate:", 0) == 0 && s[8] >= '0' &&
                               s[8] <= '9';
            if (level || s == "none" || s == "deflate" || s == "lz4" || s == "zstd") return {};
            return "'" + s + "': expected none, deflate, deflate:LEVEL (0..9), lz4 or zstd";
          },
          ""))
      ->type_name("none|deflate[:LEVEL]|lz4|zstd")
      ->capture_default_str();
}

log::Hdf5WriteOptions hdf5_write_options(const std::string& text) {
  return log::parse_hdf5_compression(text, "--compression");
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
          ""))
      ->type_name("N|auto")
      ->capture_default_str();
}

std::pair<double, double> parse_lo_hi(const std::string& command, const std::string& option,
                                      const std::string& text, const std::string& example) {
  const auto comma = text.find(',');
  const std::optional<double> lo =
      comma == std::string::npos ? std::nullopt : parse_finite(text.substr(0, comma));
  const std::optional<double> hi =
      comma == std::string::npos ? std::nullopt : parse_finite(text.substr(comma + 1));
  if (!lo || !hi) {
    throw ConfigError(command + " " + option + ": '" + display_value(text) +
                      "': expected LO,HI (two finite numbers, e.g. " + example + ")");
  }
  return {*lo, *hi};
}

void RangeOption::apply(const std::string& command, const std::string& example,
                        Range& target) const {
  if (option->count() == 0) return;
  const auto [lo, hi] = parse_lo_hi(command, option->get_name(), text, example);
  target = {lo, hi};
}

CLI::Option* add_range_option(CLI::App& cmd, const std::string& flag, RangeOption& into,
                              const Range& def, const std::string& what) {
  into.option =
      cmd.add_option(flag, into.text, what)->type_name("LO,HI")->default_str(format_range(def));
  return into.option;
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

namespace {

/// "12 s", "3 min 05 s", "2 h 07 min": an ETA or elapsed time at the precision that matters.
std::string duration_text(double s) {
  const auto t = static_cast<long long>(std::llround(std::max(0.0, s)));
  char buf[48];
  if (t < 60) {
    std::snprintf(buf, sizeof buf, "%lld s", t);
  } else if (t < 3600) {
    std::snprintf(buf, sizeof buf, "%lld min %02lld s", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lld h %02lld min", t / 3600, t % 3600 / 60);
  }
  return buf;
}

/// The bar's state, shared by the copies of the callback (std::function copies its target).
struct Bar {
  std::string unit;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double drawn_at = -1.0;  ///< [s] since t0; < 0: never drawn
  int drawn_percent = -1;
  int drawn_width = 0;  ///< characters of the last line drawn
  bool finished = false;

  void draw(std::int64_t done, std::int64_t total) {
    if (finished) return;
    constexpr int kWidth = 30;
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const bool last = done >= total;
    const int percent = last ? 100 : static_cast<int>(100 * done / total);
    // A redraw per percent or per half second: a long job on a log file stays a few lines.
    if (!last && percent == drawn_percent && s - drawn_at < 0.5) return;
    drawn_percent = percent;
    drawn_at = s;
    const auto filled = static_cast<std::size_t>(last ? kWidth : kWidth * done / total);
    std::string bar(filled, '=');
    bar.resize(kWidth, ' ');
    std::string eta;
    if (!last) {
      eta = done > 0 ? ", ETA " + duration_text(s * static_cast<double>(total - done) /
                                                static_cast<double>(done))
                     : ", ETA --";
    }
    char line[256];
    const int n = std::snprintf(line, sizeof line, "[%s] %3d%% %lld/%lld %s, %s%s", bar.c_str(),
                                percent, static_cast<long long>(done),
                                static_cast<long long>(total), unit.c_str(),
                                duration_text(s).c_str(), eta.c_str());
    // Blanks over the rest of a longer previous line (the ETA shrinks).
    std::fprintf(stderr, "\r%s%*s", line, std::max(0, drawn_width - n), "");
    drawn_width = n;
    if (last) {
      std::fputc('\n', stderr);
      finished = true;
    }
    std::fflush(stderr);
  }
};

}  // namespace

Progress progress_bar(bool forced, std::string unit) {
  if (!forced && ::isatty(STDERR_FILENO) != 1) return {};
  auto bar = std::make_shared<Bar>();
  bar->unit = std::move(unit);
  return [bar](std::int64_t done, std::int64_t total) { bar->draw(done, total); };
}

CLI::Option* add_progress_flag(CLI::App& cmd, bool& flag) {
  return cmd.add_flag("--progress", flag,
                      "Progress bar with an ETA on stderr, also when it is not a terminal");
}

namespace {
/// A parameter set twice on the command line is refused, as a key given twice in a file is: the
/// last one won, unremarked.
void check_distinct_sets(const std::vector<std::string>& sets) {
  std::map<std::string, std::string> seen;
  for (const std::string& s : sets) {
    std::string key = s.substr(0, s.find('='));
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    const auto [it, fresh] = seen.emplace(key, s);
    if (!fresh) {
      throw ConfigError("--set " + key + " given twice ('" + it->second + "', '" + s +
                        "'): give each parameter once");
    }
  }
}
}  // namespace

recognizer::Params recognizer_params(const std::string& params_file,
                                     const std::vector<std::string>& sets,
                                     recognizer::Params base) {
  check_distinct_sets(sets);
  if (!params_file.empty()) base = recognizer::load_params(params_file);
  for (const auto& s : sets) recognizer::set_param(base, s);
  for (const std::string& w : recognizer::advisories(base)) {
    std::fprintf(stderr, "dteach: warning: %s\n", w.c_str());
  }
  return base;
}

void note_locked_only(std::size_t count, std::size_t total, const std::string& first) {
  write_stream(stderr, "dteach: note: per-state sets: " + std::to_string(count) + " of " +
                           std::to_string(total) + " logs have no state channel (first: " + first +
                           "); they are recognized with the locked set (the base map with its "
                           "locked: overrides) alone\n");
}

recognizer::ParamSets recognizer_param_sets(const std::string& params_file,
                                            const std::vector<std::string>& sets,
                                            const recognizer::Params& base) {
  check_distinct_sets(sets);
  recognizer::ParamSets out =
      params_file.empty() ? recognizer::same_sets(base) : recognizer::load_param_sets(params_file);
  for (const auto& s : sets) {
    recognizer::set_param(out.locked, s);
    recognizer::set_param(out.force_free, s);
  }
  for (const std::string& w : recognizer::advisories(out.locked)) {
    std::fprintf(stderr, "dteach: warning: %s\n", w.c_str());
  }
  if (out.per_state()) {
    for (const std::string& w : recognizer::advisories(out.force_free)) {
      std::fprintf(stderr, "dteach: warning: force_free set: %s\n", w.c_str());
    }
  }
  return out;
}

namespace {

/// --base-link / --tip-link, which pick the chain of `urdf` and so need it.
void add_chain_options(CLI::App& cmd, ModelArgs& args, CLI::Option* urdf) {
  cmd.add_option("--base-link", args.base_link, "Chain base link in --urdf")
      ->type_name("LINK")
      ->capture_default_str()
      ->needs(urdf);
  cmd.add_option("--tip-link", args.tip_link, "Chain tip link in --urdf")
      ->type_name("LINK")
      ->capture_default_str()
      ->needs(urdf);
}

}  // namespace

void add_model_options(CLI::App& cmd, ModelArgs& args) {
  CLI::Option* urdf =
      cmd.add_option("--urdf", args.urdf,
                     "Robot URDF (default: the built-in Panda model); needs --calibration")
          ->transform(shipped_file("--urdf"))
          ->check(input_file())
          ->type_name("FILE");
  CLI::Option* calib =
      cmd.add_option("--calibration", args.calibration,
                     "Calibration YAML whose model: section (joints, link inertial overrides, e.g. "
                     "from dteach identify) is the robot model; alone: on the built-in Panda URDF")
          ->transform(shipped_file("--calibration"))
          ->check(input_file())
          ->type_name("FILE");
  urdf->needs(calib);
  add_chain_options(cmd, args, urdf);
  std::string presets;
  for (const std::string& p : model::payload_presets()) presets += (presets.empty() ? "" : ", ") + p;
  cmd.add_option("--payload", args.payload,
                 "Load on the flange: M,X,Y,Z (a point mass [kg] at [m] in the flange frame), a "
                 "preset (" + presets + ") or a payload YAML (payload: map, e.g. "
                 "calibration/payloads/franka-hand.yaml); replaces the calibration's")
      ->transform(shipped_file("--payload"))
      ->type_name("M,X,Y,Z|PRESET|FILE");
}

CLI::Option* add_zero_offset_option(CLI::App& cmd, std::string& mode) {
  return cmd
      .add_option("--zero-offset", mode,
                  "Remove tau_ext's standstill offset before the recognizer: start (mean of the "
                  "first still interval) or standstill (then slow tracking while still, never "
                  "in a tap); docs/recognizer.md")
      ->check(CLI::Validator(CLI::IsMember({"none", "start", "standstill"})).description(""))
      ->type_name("none|start|standstill")
      ->default_str("none");
}

recognizer::OffsetParams zero_offset(const std::string& mode) {
  recognizer::OffsetParams p;
  p.mode = recognizer::parse_zero_offset(mode.empty() ? "none" : mode, "--zero-offset");
  return p;
}

std::string zero_offset_line(const recognizer::OffsetParams& p) {
  const std::string line = recognizer::describe(p);
  return line.empty() ? line : line + "\n";
}

void add_urdf_options(CLI::App& cmd, ModelArgs& args) {
  CLI::Option* urdf =
      cmd.add_option("--urdf", args.urdf, "Robot URDF (default: the built-in Panda model)")
          ->transform(shipped_file("--urdf"))
          ->check(input_file())
          ->type_name("FILE");
  add_chain_options(cmd, args, urdf);
}

std::optional<model::RobotModel> load_model(const ModelArgs& args) {
  model::ModelSource source;
  source.calibration = args.calibration;
  source.urdf = args.urdf;
  source.base_link = args.base_link;
  source.tip_link = args.tip_link;
  source.payload = args.payload;
  return model::load_model(source);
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

std::vector<std::filesystem::path> LogInputArgs::files() const {
  if (columns.empty() || log::column_preset(columns)) return {};
  return {std::filesystem::path(columns)};
}

void add_log_input_options(CLI::App& cmd, LogInputArgs& args) {
  std::string presets;
  for (std::string_view p : log::column_presets()) presets += (presets.empty() ? "" : ", ") + std::string(p);
  cmd.add_option("--columns", args.columns,
                 "Column map of CSV logs in another layout: a preset (" + presets +
                     ") or a YAML file with a columns: section (docs/formats.md)")
      ->type_name("PRESET|FILE");
  cmd.add_flag("--no-sanity", args.no_sanity,
               "Skip the sanity checks of the logs against the robot (time unit, degrees, limits)");
  cmd.add_option("--topic", args.topic,
                 "ROS 2 bags: the topic to read (default: the one FrankaState topic, else the one "
                 "JointState topic)")
      ->type_name("NAME");
  cmd.add_option("--time", args.time,
                 "ROS 2 bags: the log's time, from the message header stamp or the bag's receive time")
      ->check([] {
        // The choices are the metavar already: no second "{header,receive}" after it.
        CLI::Validator v = CLI::IsMember({"header", "receive"});
        v.description("");
        return v;
      }())
      ->type_name("header|receive")
      ->capture_default_str();
}

log::BagOptions bag_options(const LogInputArgs& args, const model::RobotModel* model) {
  log::BagOptions o;
  o.topic = args.topic;
  o.time = args.time == "receive" ? log::BagTime::receive : log::BagTime::header;
  if (model) {
    for (const model::JointCalibration& j : model->calibration().joints) o.joint_names.push_back(j.name);
    o.robot = model->calibration().robot;
  }
  return o;
}

std::shared_ptr<const log::ColumnMap> column_map(const LogInputArgs& args,
                                                 const std::string& params_file) {
  if (!args.columns.empty()) return std::make_shared<const log::ColumnMap>(log::load_column_map(args.columns));
  if (params_file.empty()) return nullptr;
  const std::string origin = "file '" + params_file + "'";
  const YAML::Node root = yaml::parse(read_text_file(params_file, "calibration file"), origin);
  if (!root.IsMap()) return nullptr;
  const auto sec = yaml::find(root, "columns", origin, "");
  if (!sec) return nullptr;
  log::ColumnMap m = log::parse_column_map(*sec, origin, "columns");
  m.name = params_file;
  return std::make_shared<const log::ColumnMap>(std::move(m));
}

namespace {
log::RobotLimits limits_of(const model::RobotModel& m) {
  log::RobotLimits l;
  const model::Calibration& c = m.calibration();
  l.robot = c.robot;
  for (const model::JointCalibration& j : c.joints) {
    l.q_min.push_back(j.q_min);
    l.q_max.push_back(j.q_max);
    l.dq_max.push_back(j.dq_max);
    l.tau_max.push_back(j.tau_max);
  }
  return l;
}
}  // namespace

void require_channel(std::span<const log::LogRef> refs, const log::ReadOptions& read,
                     log::Channel channel, const std::string& why) {
  for (const log::LogRef& ref : refs) {
    if (!log::open_log(ref, read)->header().layout.has_channel(channel)) {
      throw InputError("file '" + ref.file.string() + "', log '" + ref.log + "': no " +
                       std::string(log::channel_name(channel)) + " column (" + why + ")");
    }
  }
}

void check_logs(std::span<const log::LogRef> refs, const log::ReadOptions& read,
                const LogInputArgs& args, const model::RobotModel* model, bool warn_only,
                int threads) {
  if (args.no_sanity) return;
  std::optional<log::RobotLimits> given;
  if (model) given = limits_of(*model);
  // Built before any worker starts: only logs that say they are a Panda's use it.
  std::optional<log::RobotLimits> panda;
  if (!given) panda = limits_of(model::RobotModel::panda());
  auto check_one = [&](const log::LogRef& ref) {
    const log::RobotLimits* limits = given ? &*given : nullptr;
    if (!limits && log::open_log(ref, read)->header().meta.robot == "panda") limits = &*panda;
    return log::check_log_sanity(ref, read, limits);
  };
  std::vector<std::string> errors;
  auto take = [&](const std::vector<log::SanityFinding>& findings) {
    for (const log::SanityFinding& f : findings) {
      const bool error = f.severity == log::Severity::error;
      if (error && !warn_only) {
        errors.push_back(f.message);
      } else {
        std::fprintf(stderr, "dteach: %s: %s\n", error ? "error" : "warning", f.message.c_str());
      }
    }
  };
  if (threads > 1 && refs.size() > 1) {
    // Logs checked on the workers, taken here in log order: the same messages in the same order
    // as one thread, and the first unreadable log in order is the one reported.
    std::vector<std::vector<log::SanityFinding>> found(refs.size());
    std::vector<std::exception_ptr> failed(refs.size());
    std::atomic<std::size_t> next{0};
    std::atomic<std::size_t> first_failed{refs.size()};
    {
      std::vector<std::jthread> pool;
      const auto workers = std::min(static_cast<std::size_t>(threads), refs.size());
      for (std::size_t w = 0; w < workers; ++w) {
        pool.emplace_back([&] {
          for (std::size_t i = next.fetch_add(1); i < refs.size() && i < first_failed.load();
               i = next.fetch_add(1)) {
            try {
              found[i] = check_one(refs[i]);
            } catch (...) {
              failed[i] = std::current_exception();
              for (std::size_t f = first_failed.load(); i < f;)
                if (first_failed.compare_exchange_weak(f, i)) break;
            }
          }
        });
      }
    }
    for (std::size_t i = 0; i < refs.size(); ++i) {
      if (failed[i]) std::rethrow_exception(failed[i]);
      take(found[i]);
    }
  } else {
    for (const log::LogRef& ref : refs) take(check_one(ref));
  }
  if (!errors.empty()) {
    // One line, as every error: the first finding and how many more (a unit mistake fails every
    // joint alike).
    throw InputError(errors.front() + (errors.size() > 1
                                           ? " (and " + std::to_string(errors.size() - 1) +
                                                 " more findings; --no-sanity skips the checks)"
                                           : " (--no-sanity skips the checks)"));
  }
}

}  // namespace dteach::cli
