// sqlite3 storage of a ROS 2 bag (rosbag2's .db3 file: a `topics` table and a `messages`
// table of CDR blobs with their receive timestamps), read with Debian's libsqlite3, read-only.
// Messages are streamed in timestamp order through rosbag2's timestamp index: memory stays
// bounded by sqlite's page cache, not by the bag.
#include <sqlite3.h>

#include <memory>
#include <string>
#include <vector>

#include "bag_source.hpp"
#include "dteach/core/error.hpp"

namespace dteach::log::detail::bag {

namespace fs = std::filesystem;

namespace {

class SqliteSource final : public Source {
 public:
  explicit SqliteSource(const fs::path& path) : name_(path.string()) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX, nullptr);
    db_.reset(db);
    if (rc != SQLITE_OK) fail("cannot be opened as an sqlite3 database");
    // Everything below reads: a corrupt or foreign file fails at the first statement.
    sqlite3_stmt* st = prepare(
        "SELECT t.id, t.name, t.type, t.serialization_format, "
        "(SELECT COUNT(*) FROM messages m WHERE m.topic_id = t.id) FROM topics t ORDER BY t.id",
        "the rosbag2 tables 'topics' (id, name, type, serialization_format) and 'messages'");
    const std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> guard(st, sqlite3_finalize);
    int r = 0;
    while ((r = sqlite3_step(st)) == SQLITE_ROW) {
      Topic t;
      ids_.push_back(sqlite3_column_int64(st, 0));
      t.name = text(st, 1);
      t.type = text(st, 2);
      t.message_encoding = text(st, 3);
      t.count = static_cast<std::uint64_t>(sqlite3_column_int64(st, 4));
      topics_.push_back(std::move(t));
    }
    if (r != SQLITE_DONE) fail(std::string("reading the topics table: ") + sqlite3_errmsg(db_.get()));
  }

  const std::vector<Topic>& topics() const override { return topics_; }

  void start(const std::string& topic) override {
    stmt_.reset(prepare(
        "SELECT id, timestamp, data FROM messages WHERE topic_id = ?1 ORDER BY timestamp, id",
        "a 'messages' table (id, topic_id, timestamp, data)"));
    sqlite3_bind_int64(stmt_.get(), 1, topic_id(topic));
    row_id_ = -1;
  }

  bool next(Message& m) override {
    if (!stmt_) return false;
    const int r = sqlite3_step(stmt_.get());
    if (r == SQLITE_DONE) {
      stmt_.reset();
      return false;
    }
    if (r != SQLITE_ROW) fail(std::string("reading the messages table: ") + sqlite3_errmsg(db_.get()));
    row_id_ = sqlite3_column_int64(stmt_.get(), 0);
    m.log_time = timestamp(stmt_.get(), 1, row_id_);
    const void* blob = sqlite3_column_blob(stmt_.get(), 2);
    const int n = sqlite3_column_bytes(stmt_.get(), 2);
    m.data = {static_cast<const std::uint8_t*>(blob), static_cast<std::size_t>(n)};
    return true;
  }

  std::string where() const override { return "messages row id " + std::to_string(row_id_); }

  bool ends(const std::string& topic, std::vector<std::uint8_t>& first, std::uint64_t& first_time,
            std::vector<std::uint8_t>& last, std::uint64_t& last_time) override {
    const auto one = [&](const char* sql, std::vector<std::uint8_t>& data, std::uint64_t& time) {
      const std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> st(
          prepare(sql, "a 'messages' table (id, topic_id, timestamp, data)"), sqlite3_finalize);
      sqlite3_bind_int64(st.get(), 1, topic_id(topic));
      const int r = sqlite3_step(st.get());
      if (r == SQLITE_DONE) return false;
      if (r != SQLITE_ROW) fail(std::string("reading the messages table: ") + sqlite3_errmsg(db_.get()));
      time = timestamp(st.get(), 0, sqlite3_column_int64(st.get(), 2));
      const auto* b = static_cast<const std::uint8_t*>(sqlite3_column_blob(st.get(), 1));
      data.assign(b, b + sqlite3_column_bytes(st.get(), 1));
      return true;
    };
    return one("SELECT timestamp, data, id FROM messages WHERE topic_id = ?1 "
               "ORDER BY timestamp, id LIMIT 1",
               first, first_time) &&
           one("SELECT timestamp, data, id FROM messages WHERE topic_id = ?1 "
               "ORDER BY timestamp DESC, id DESC LIMIT 1",
               last, last_time);
  }

 private:
  /// Column `col` of the row: rosbag2's receive time, INTEGER nanoseconds >= 0. sqlite converts
  /// any other type without a word (a REAL 1e30 became INT64_MAX, text 0), so it is refused.
  [[nodiscard]] std::uint64_t timestamp(sqlite3_stmt* st, int col, sqlite3_int64 id) const {
    // Called per message: the row's name is formed only for a refusal.
    const auto row = [id] { return "messages row id " + std::to_string(id) + ": timestamp "; };
    const int type = sqlite3_column_type(st, col);
    if (type != SQLITE_INTEGER) {
      fail(row() + "is " +
           (type == SQLITE_FLOAT  ? std::string("a REAL")
            : type == SQLITE_TEXT ? std::string("TEXT")
            : type == SQLITE_NULL ? std::string("NULL")
                                  : std::string("a BLOB")) +
           ", expected INTEGER nanoseconds");
    }
    const sqlite3_int64 ts = sqlite3_column_int64(st, col);
    if (ts < 0) fail(row() + std::to_string(ts) + " is negative");
    return static_cast<std::uint64_t>(ts);
  }

  struct CloseDb {
    void operator()(sqlite3* db) const noexcept { sqlite3_close(db); }
  };

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError("file '" + name_ + "': " + what);
  }

  sqlite3_stmt* prepare(const char* sql, const char* expected) const {
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(db_.get(), sql, -1, &st, nullptr) != SQLITE_OK) {
      fail(std::string("not a rosbag2 sqlite3 storage (") + sqlite3_errmsg(db_.get()) +
           "); expected " + expected);
    }
    return st;
  }

  static std::string text(sqlite3_stmt* st, int col) {
    const unsigned char* p = sqlite3_column_text(st, col);
    return p ? std::string(reinterpret_cast<const char*>(p)) : std::string();
  }

  sqlite3_int64 topic_id(const std::string& topic) const {
    for (std::size_t i = 0; i < topics_.size(); ++i) {
      if (topics_[i].name == topic) return ids_[i];
    }
    return -1;
  }

  std::string name_;
  std::unique_ptr<sqlite3, CloseDb> db_;
  std::vector<Topic> topics_;
  std::vector<sqlite3_int64> ids_;
  std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)> stmt_{nullptr, sqlite3_finalize};
  sqlite3_int64 row_id_ = -1;
};

}  // namespace

std::unique_ptr<Source> open_sqlite(const fs::path& file) {
  return std::make_unique<SqliteSource>(file);
}

}  // namespace dteach::log::detail::bag
