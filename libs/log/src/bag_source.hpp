#pragma once
/// The storages of a ROS 2 bag behind one interface: the topics with their types and message
/// counts, and the messages of one topic in recorded order. MCAP (mcap_reader.cpp) and sqlite3
/// (rosbag_sqlite.cpp); the bag log reader (bag_reader.cpp) decodes what they deliver.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace dteach::log::detail::bag {

struct Topic {
  std::string name;
  std::string type;              ///< "sensor_msgs/msg/JointState"
  std::string message_encoding;  ///< "cdr"
  std::string schema_encoding;   ///< "ros2msg"; empty when the storage has no schema
  std::string schema;            ///< the schema text (MCAP), empty when none
  std::string schema_where;      ///< where the schema was found, for messages
  std::uint64_t count = 0;
};

struct Message {
  std::uint64_t log_time = 0;  ///< receive time [ns since the epoch]
  std::span<const std::uint8_t> data;
};

class Source {
 public:
  virtual ~Source() = default;
  /// Every topic of the storage, in first-seen / id order.
  [[nodiscard]] virtual const std::vector<Topic>& topics() const = 0;
  /// Starts (or restarts) reading the messages of `topic`.
  virtual void start(const std::string& topic) = 0;
  /// The next message of the started topic; its data stays valid until the next call. False at
  /// the end. InputError naming the file and record for a storage that does not read.
  virtual bool next(Message& m) = 0;
  /// "record at offset N" / "messages row id N": where the last message came from.
  [[nodiscard]] virtual std::string where() const = 0;
  /// The first and last message of `topic` in reading order (copies), without reading every
  /// message where the storage has an index. False when the topic has no messages.
  virtual bool ends(const std::string& topic, std::vector<std::uint8_t>& first,
                    std::uint64_t& first_time, std::vector<std::uint8_t>& last,
                    std::uint64_t& last_time) = 0;
  /// Problems the reading survives (a truncated file), one line each.
  [[nodiscard]] virtual std::vector<std::string> warnings() const { return {}; }
};

[[nodiscard]] std::unique_ptr<Source> open_mcap(const std::filesystem::path& file);
[[nodiscard]] std::unique_ptr<Source> open_sqlite(const std::filesystem::path& file);

}  // namespace dteach::log::detail::bag
