// ROS 2 bag back-end: a rosbag2 directory (metadata.yaml + its storage files) or a bare .mcap /
// .db3 file read as one log: the topic chosen (ReadOptions::bag), its messages decoded from CDR
// (ros_messages.hpp) into samples, joints matched by name, time from the header stamp or the
// receive time, relative to the first message. Streams: the storage delivers one message at a
// time (bag_source.hpp).
#include <algorithm>
#include <cstdio>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bag_source.hpp"
#include "cdr.hpp"
#include "dteach/core/atomic_file.hpp"
#include "dteach/core/yaml.hpp"
#include "internal.hpp"
#include "ros_messages.hpp"

namespace dteach::log {

namespace fs = std::filesystem;
using detail::bag::Message;
using detail::bag::Source;
using detail::bag::Topic;
namespace ros = detail::ros;

namespace {

enum class Storage { mcap, sqlite3 };

struct BagFiles {
  Storage storage = Storage::mcap;
  std::vector<fs::path> files;
};

std::string read_text(const fs::path& p) {
  // Checked first: opening a FIFO waits for a writer (the run hung).
  std::error_code ec;
  if (!fs::is_regular_file(p, ec))
    throw InputError("file '" + p.string() + "': not a regular file");
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) throw InputError("file '" + p.string() + "': cannot be opened");
  std::string s;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) {
    s.append(buf, n);
    if (s.size() > (std::size_t{64} << 20)) {
      std::fclose(f);
      throw InputError("file '" + p.string() + "': larger than 64 MiB; not a rosbag2 metadata.yaml");
    }
  }
  std::fclose(f);
  return s;
}

Storage storage_of_name(const fs::path& f) {
  return lower_extension(f) == ".db3" ? Storage::sqlite3 : Storage::mcap;
}

/// The storage files a bag reads, from its metadata.yaml (rosbag2_bagfile_information).
BagFiles bag_files(const fs::path& bag) {
  std::error_code ec;
  BagFiles out;
  if (!fs::is_directory(bag, ec)) {
    out.storage = storage_of_name(bag);
    out.files.push_back(bag);
    return out;
  }
  const fs::path meta = bag / "metadata.yaml";
  if (!fs::exists(meta, ec)) {
    throw InputError("directory '" + bag.string() +
                     "': not a rosbag2 bag (it has no metadata.yaml)");
  }
  const std::string origin = "file '" + meta.string() + "'";
  const YAML::Node root = yaml::parse(read_text(meta), origin);
  if (!root.IsMap()) yaml::fail(origin, root, "", "expected a map with rosbag2_bagfile_information");
  const auto info = yaml::find(root, "rosbag2_bagfile_information", origin, "");
  if (!info) yaml::fail(origin, root, "", "rosbag2_bagfile_information is missing");
  const std::string path = "rosbag2_bagfile_information";
  const auto sid = yaml::find(*info, "storage_identifier", origin, path);
  if (!sid) yaml::fail(origin, *info, path, "storage_identifier is missing (mcap or sqlite3)");
  const std::string storage = yaml::scalar(*sid, origin, path + ".storage_identifier");
  if (storage == "mcap") {
    out.storage = Storage::mcap;
  } else if (storage == "sqlite3") {
    out.storage = Storage::sqlite3;
  } else {
    yaml::fail(origin, *sid, path + ".storage_identifier",
               "storage '" + display_value(storage) + "' is not supported (expected mcap or sqlite3)");
  }
  for (const char* key : {"compression_mode", "compression_format"}) {
    const auto c = yaml::find(*info, key, origin, path);
    if (!c || c->IsNull()) continue;
    const std::string v = yaml::scalar(*c, origin, path + "." + key);
    if (!v.empty() && v != "none" && v != "NONE") {
      yaml::fail(origin, *c, path + "." + key,
                 "rosbag2 file/message compression ('" + display_value(v) +
                     "') is not supported; decompress the bag with `ros2 bag convert` (MCAP chunk "
                     "compression is read as it is)");
    }
  }
  const auto files = yaml::find(*info, "relative_file_paths", origin, path);
  if (!files) yaml::fail(origin, *info, path, "relative_file_paths is missing");
  for (const YAML::Node& f : yaml::items(*files, origin, path + ".relative_file_paths",
                                         "a list of storage files")) {
    const fs::path rel = yaml::scalar(f, origin, path + ".relative_file_paths", "a file name");
    // rosbag2 writes names relative to the bag directory; older versions prefixed the bag's name.
    fs::path p = bag / rel.filename();
    if (!fs::exists(p, ec)) {
      throw InputError("bag '" + bag.string() + "': storage file '" + p.string() +
                       "' named by metadata.yaml (relative_file_paths) does not exist");
    }
    if (!fs::is_regular_file(p, ec)) {
      throw InputError("bag '" + bag.string() + "': storage file '" + p.string() +
                       "' named by metadata.yaml (relative_file_paths) is not a regular file");
    }
    out.files.push_back(p);
  }
  if (out.files.empty()) {
    yaml::fail(origin, *files, path + ".relative_file_paths", "names no storage file");
  }
  return out;
}

std::vector<std::string> panda_joints() {
  std::vector<std::string> j;
  for (int i = 1; i <= 7; ++i) j.push_back("panda_joint" + std::to_string(i));
  return j;
}

/// Warnings go to stderr once per process and file: a log is opened several times by one
/// command (sanity checks, then the work).
void print_once(const std::string& w) {
  static std::mutex m;
  static std::set<std::string> said;
  const std::lock_guard<std::mutex> lock(m);
  if (said.insert(w).second) std::fprintf(stderr, "dteach: warning: %s\n", w.c_str());
}

std::string topic_list(const std::vector<Topic>& topics, bool decodable_only) {
  std::string s;
  for (const Topic& t : topics) {
    if (decodable_only && (!ros::message_type(t.type) || t.count == 0)) continue;
    s += (s.empty() ? "" : ", ") + std::string("'") + display_value(t.name, 80) + "' (" +
         display_value(t.type, 80) + ", " + std::to_string(t.count) + " messages)";
  }
  return s.empty() ? "none" : s;
}

class BagLogReader final : public LogReader {
 public:
  BagLogReader(const LogRef& ref, const ReadOptions& options)
      : where_(detail::where_of(ref)), options_(options) {
    header_.ref = ref;
    const BagFiles bf = bag_files(ref.file);
    for (const fs::path& f : bf.files) {
      sources_.push_back(bf.storage == Storage::mcap ? detail::bag::open_mcap(f)
                                                     : detail::bag::open_sqlite(f));
      files_.push_back(f);
    }
    merge_topics();
    const Topic& topic = select_topic();
    topic_ = topic.name;
    check_topic(topic, bf);

    std::vector<std::string> joints = options.bag.joint_names;
    const bool panda = joints.empty();
    if (panda) joints = panda_joints();
    try {
      decoder_.emplace(*ros::message_type(topic.type), joints);
    } catch (const ros::Mismatch& e) {
      fail_topic(e.what());
    }
    find_extent(topic);

    Metadata& meta = header_.meta;
    meta.name = ref.log;
    meta.robot = !options.bag.robot.empty() ? options.bag.robot : panda ? "panda" : "";
    meta.dof = header_.layout.dof;
    meta.source = "ROS 2 bag (" + std::string(bf.storage == Storage::mcap ? "mcap" : "sqlite3") +
                  "), topic " + topic.name + " (" + topic.type + ")";
    meta.extra["ros_topic"] = topic.name;
    meta.extra["ros_type"] = topic.type;
    meta.extra["ros_time"] = options.bag.time == BagTime::header ? "header stamp" : "receive time";
    meta.extra["dteach_time_origin"] = std::to_string(origin_) + " ns";
    validate_layout(header_.layout, meta, where_);

    const fs::path sidecar = labels_sidecar_path(ref.file);
    std::error_code ec;
    if (fs::exists(sidecar, ec)) header_.labels = detail::read_labels_sidecar(sidecar, ref, header_);
    validate_labels(header_.labels, header_.t_first, header_.t_last, header_.layout.dof, where_);
    for (const auto& s : sources_) {
      for (const std::string& w : s->warnings()) header_.warnings.push_back(w);
    }
    for (const std::string& w : header_.warnings) print_once(w);
    validator_.emplace(header_.layout, options);
    restart();
  }

  const LogHeader& header() const noexcept override { return header_; }
  long long non_finite_count() const noexcept override { return validator_->non_finite_count(); }

  bool next(SampleBlock& block, Index max_rows) override {
    if (max_rows < 1) {
      throw ConfigError("LogReader::next: max_rows = " + std::to_string(max_rows) + ", must be >= 1");
    }
    const Index n = std::min(max_rows, header_.samples - pos_);
    block.resize(header_.layout, n);
    block.first = pos_;
    if (n == 0) {
      Message m;
      if (pull(m)) changed("has more messages");
      return false;
    }
    const Layout& layout = header_.layout;
    for (Index r = 0; r < n; ++r) {
      Message m;
      if (!pull(m)) changed("has fewer messages");
      ros::Row row;
      row.q = block[Channel::q].row(r).data();
      row.dq = block[Channel::dq].row(r).data();
      row.tau_J = layout.has_channel(Channel::tau_J) ? block[Channel::tau_J].row(r).data() : nullptr;
      row.tau_ext = layout.has_channel(Channel::tau_ext) ? block[Channel::tau_ext].row(r).data() : nullptr;
      decode(m, row, pos_ + r);
      block.t[r] = seconds(time_of(m, row), pos_ + r);
    }
    validator_->check(block, where_, pos_);
    pos_ += n;
    return true;
  }

 private:
  [[noreturn]] void fail_topic(const std::string& what) const {
    throw InputError(context_message(where_, "topic '" + display_value(topic_, 80) + "': " + what));
  }

  void merge_topics() {
    for (const auto& s : sources_) {
      for (const Topic& t : s->topics()) {
        auto it = std::find_if(topics_.begin(), topics_.end(),
                               [&](const Topic& x) { return x.name == t.name; });
        if (it == topics_.end()) {
          topics_.push_back(t);
        } else {
          it->count += t.count;
        }
      }
    }
  }

  const Topic& select_topic() {
    if (!options_.bag.topic.empty()) {
      for (const Topic& t : topics_) {
        if (t.name == options_.bag.topic) return t;
      }
      throw InputError(context_message(where_, "no topic '" + display_value(options_.bag.topic, 80) +
                                                   "' in the bag (topics: " +
                                                   topic_list(topics_, false) + ")"));
    }
    for (const ros::MessageType want : {ros::MessageType::franka_state, ros::MessageType::joint_state}) {
      std::vector<const Topic*> found;
      for (const Topic& t : topics_) {
        if (t.count > 0 && ros::message_type(t.type) == want) found.push_back(&t);
      }
      if (found.size() == 1) return *found.front();
      if (found.size() > 1) {
        throw InputError(context_message(
            where_, std::to_string(found.size()) + " " + std::string(ros::type_name(want)) +
                        " topics; choose one with --topic (candidates: " +
                        topic_list(topics_, true) + ")"));
      }
    }
    throw InputError(context_message(
        where_, "no " + std::string(ros::kFrankaStateType) + " or " +
                    std::string(ros::kJointStateType) + " topic with messages (topics: " +
                    topic_list(topics_, false) + ")"));
  }

  void check_topic(const Topic& t, const BagFiles& bf) {
    const auto type = ros::message_type(t.type);
    if (!type) {
      fail_topic("type '" + display_value(t.type, 80) + "' is not one dteach decodes (" +
                 std::string(ros::kJointStateType) + ", " + std::string(ros::kFrankaStateType) + ")");
    }
    if (t.count == 0) fail_topic("has no messages");
    if (t.message_encoding != "cdr") {
      fail_topic("message encoding '" + display_value(t.message_encoding) + "' is not cdr");
    }
    if (!t.schema.empty() && t.schema_encoding == "ros2msg") {
      const std::string diff = ros::schema_mismatch(*type, t.schema);
      if (!diff.empty()) {
        fail_topic("the schema (" + t.schema_where + " in '" +
                   (bf.files.empty() ? std::string() : bf.files.front().string()) +
                   "') does not match the declared type " + t.type + ": " + diff);
      }
    }
  }

  /// Decodes `m` into `row`: a payload that does not decode is located by its sample index
  /// (`row N`), the storage record and the byte in the message.
  void decode(const Message& m, ros::Row& row, Index index) {
    try {
      decoder_->decode(m.data, row);
    } catch (const detail::cdr::CdrError& e) {
      message_fail(index, e.what() + std::string(" (at byte ") + std::to_string(e.offset()) +
                              " of the message)");
    } catch (const ros::Mismatch& e) {
      message_fail(index, e.what());
    }
  }

  [[noreturn]] void message_fail(Index index, const std::string& what) const {
    Where w = where_;
    w.row = static_cast<long long>(index);
    const std::string at = cur_ < sources_.size() ? sources_[cur_]->where() : std::string("end");
    throw InputError(context_message(w, "topic '" + display_value(topic_, 80) + "', message " +
                                            std::to_string(index + 1) + " (" + at + "): " + what));
  }

  std::int64_t time_of(const Message& m, const ros::Row& row) const {
    return options_.bag.time == BagTime::header ? row.stamp_ns : static_cast<std::int64_t>(m.log_time);
  }

  double seconds(std::int64_t ns, Index) const {
    // Integer nanoseconds first: an epoch time in double seconds would lose ~0.2 us.
    return static_cast<double>(ns - origin_) / 1e9;
  }

  void find_extent(const Topic& topic) {
    std::vector<std::uint8_t> first, last, f2, l2;
    std::uint64_t ft = 0, lt = 0, ft2 = 0, lt2 = 0;
    bool any = false;
    for (const auto& s : sources_) {
      if (!s->ends(topic.name, f2, ft2, l2, lt2)) continue;
      if (!any) {
        first = f2;
        ft = ft2;
      }
      last = l2;
      lt = lt2;
      any = true;
    }
    if (!any) fail_topic("has no messages");
    Layout layout;
    ros::Row r1, r2;
    std::vector<double> buf(4 * 16);
    auto bind = [&buf](ros::Row& r) {
      r.q = buf.data();
      r.dq = buf.data() + 16;
      r.tau_J = buf.data() + 32;
      r.tau_ext = buf.data() + 48;
    };
    try {
      header_.layout = decoder_->layout_of(first);
      bind(r1);
      decoder_->decode(first, r1);
    } catch (const detail::cdr::CdrError& e) {
      fail_topic("message 1 does not decode: " + std::string(e.what()) + " (at byte " +
                 std::to_string(e.offset()) + " of the message)");
    } catch (const ros::Mismatch& e) {
      fail_topic("message 1: " + std::string(e.what()));
    }
    try {
      bind(r2);
      decoder_->decode(last, r2);
    } catch (const detail::cdr::CdrError& e) {
      fail_topic("the last message does not decode: " + std::string(e.what()) + " (at byte " +
                 std::to_string(e.offset()) + " of the message)");
    } catch (const ros::Mismatch& e) {
      fail_topic("the last message: " + std::string(e.what()));
    }
    Message m1{ft, first}, m2{lt, last};
    origin_ = time_of(m1, r1);
    header_.samples = static_cast<Index>(topic.count);
    header_.t_first = 0.0;
    header_.t_last = seconds(time_of(m2, r2), header_.samples - 1);
    if (header_.samples > 1 && !(header_.t_last > 0.0)) {
      fail_topic("the last message's time is not after the first one's (" +
                 std::string(options_.bag.time == BagTime::header ? "header stamps" : "receive times") +
                 "); timestamps must be strictly increasing" +
                 (options_.bag.time == BagTime::header ? " (try --time receive)" : ""));
    }
  }

  void restart() {
    cur_ = 0;
    if (!sources_.empty()) sources_[0]->start(topic_);
  }

  bool pull(Message& m) {
    while (cur_ < sources_.size()) {
      if (sources_[cur_]->next(m)) return true;
      if (++cur_ < sources_.size()) sources_[cur_]->start(topic_);
    }
    return false;
  }

  [[noreturn]] void changed(const std::string& what) const {
    throw InputError(context_message(where_, "topic '" + display_value(topic_, 80) + "': the bag " +
                                                 what + " than when it was opened (" +
                                                 std::to_string(header_.samples) +
                                                 "); was it changed while being read?"));
  }

  LogHeader header_;
  Where where_;
  ReadOptions options_;
  std::vector<std::unique_ptr<Source>> sources_;
  std::vector<fs::path> files_;
  std::vector<Topic> topics_;
  std::string topic_;
  std::optional<ros::Decoder> decoder_;
  std::optional<SampleValidator> validator_;
  std::int64_t origin_ = 0;
  std::size_t cur_ = 0;
  Index pos_ = 0;
};

}  // namespace

bool detail::is_bag_directory(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && fs::exists(p / "metadata.yaml", ec);
}

bool detail::is_bag_file_name(const fs::path& p) {
  const std::string e = lower_extension(p);
  return e == ".mcap" || e == ".db3";
}

std::string detail::bag_log_name(const fs::path& bag) { return bag.stem().string(); }

std::vector<fs::path> detail::bag_files_read(const fs::path& bag) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(bag, ec)) return out;
  out.push_back(bag / "metadata.yaml");
  try {
    for (auto& f : bag_files(bag).files) out.push_back(std::move(f));
  } catch (const Error&) {
    // An unreadable bag is the reader's to report; its directory is still an input.
  }
  return out;
}

std::unique_ptr<LogReader> detail::open_bag_log(const LogRef& ref, const ReadOptions& options) {
  if (options.columns) {
    throw InputError(context_message(
        detail::where_of(ref), "a column map applies to CSV logs in another layout; a ROS 2 bag's "
                               "messages are decoded by type (read it without --columns)"));
  }
  return std::make_unique<BagLogReader>(ref, options);
}

}  // namespace dteach::log
