// MCAP storage of a ROS 2 bag: read through the summary's chunk indexes when the file has them
// (chunks without the topic are skipped), otherwise by streaming the records from the start.
// Memory is bounded by one chunk either way. A file cut short (a crash while recording: no
// summary, the last chunk incomplete) gives every message whose record is complete, with a
// warning; everything else that does not parse is an InputError naming the file and offset.
#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "bag_source.hpp"
#include "dteach/core/error.hpp"
#include "mcap_records.hpp"

namespace dteach::log::detail::bag {

namespace fs = std::filesystem;
using namespace detail::mcap;

namespace {

std::string hex_opcode(std::uint8_t op) {
  char b[8];
  std::snprintf(b, sizeof b, "0x%02x", op);
  return b;
}

class File {
 public:
  explicit File(const fs::path& path) : name_(path.string()) {
    f_ = std::fopen(path.c_str(), "rb");
    if (!f_) throw InputError("file '" + name_ + "': cannot be opened");
    std::error_code ec;
    size_ = fs::file_size(path, ec);
    if (ec) throw InputError("file '" + name_ + "': cannot read its size");
  }
  ~File() {
    if (f_) std::fclose(f_);
  }
  File(const File&) = delete;
  File& operator=(const File&) = delete;
  [[nodiscard]] std::uint64_t size() const noexcept { return size_; }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// Reads up to n bytes at `offset` into `out`; returns the count (short at the end of file).
  std::size_t read(std::uint64_t offset, std::size_t n, std::vector<std::uint8_t>& out) {
    // Never more than the file holds: a cut record's declared length must not size a buffer.
    n = static_cast<std::size_t>(std::min<std::uint64_t>(n, offset < size_ ? size_ - offset : 0));
    out.resize(n);
    if (fseeko(f_, static_cast<off_t>(offset), SEEK_SET) != 0) {
      throw InputError("file '" + name_ + "': cannot seek to offset " + std::to_string(offset));
    }
    const std::size_t got = std::fread(out.data(), 1, n, f_);
    if (got < n && std::ferror(f_)) {
      throw InputError("file '" + name_ + "': read error at offset " + std::to_string(offset));
    }
    out.resize(got);
    return got;
  }

 private:
  std::string name_;
  std::FILE* f_ = nullptr;
  std::uint64_t size_ = 0;
};

class McapSource final : public Source {
 public:
  explicit McapSource(const fs::path& path) : file_(path) {
    std::vector<std::uint8_t> magic;
    if (file_.read(0, 8, magic) < 8 || !std::equal(magic.begin(), magic.end(), kMagic)) {
      fail_at(0, "not an MCAP file (no MCAP magic at the start)");
    }
    if (!read_summary()) scan();
    for (const auto& [id, ch] : channels_) add_topic(ch);
  }

  const std::vector<Topic>& topics() const override { return topics_; }
  std::vector<std::string> warnings() const override { return warnings_; }

  void start(const std::string& topic) override {
    wanted_.clear();
    for (const auto& [id, ch] : channels_) {
      if (ch.topic == topic) wanted_.insert(id);
    }
    next_index_ = 0;
    pos_ = 8;
    in_chunk_ = false;
    done_ = false;
  }

  bool next(Message& m) override {
    MessageView v;
    if (!next_message(v)) return false;
    m.log_time = v.log_time;
    m.data = v.data;
    return true;
  }

  std::string where() const override {
    return in_chunk_ ? "chunk at offset " + std::to_string(chunk_offset_) +
                           ", message record at byte " + std::to_string(record_offset_) +
                           " of its records"
                     : "message record at offset " + std::to_string(record_offset_);
  }

  bool ends(const std::string& topic, std::vector<std::uint8_t>& first, std::uint64_t& first_time,
            std::vector<std::uint8_t>& last, std::uint64_t& last_time) override {
    if (!indexed_) {
      const auto it = ends_.find(topic);
      if (it == ends_.end()) return false;
      first = it->second.first;
      first_time = it->second.first_time;
      last = it->second.last;
      last_time = it->second.last_time;
      return true;
    }
    start(topic);
    // The first chunk holding the topic gives the first message, the last one the last.
    const std::vector<const ChunkIndex*> with = chunks_with_topic();
    if (with.empty()) return false;
    MessageView v;
    bool found = false;
    read_chunk(*with.front(), [&](const MessageView& mv) {
      if (found) return;
      first.assign(mv.data.begin(), mv.data.end());
      first_time = mv.log_time;
      found = true;
    });
    if (!found) return false;
    read_chunk(*with.back(), [&](const MessageView& mv) {
      last.assign(mv.data.begin(), mv.data.end());
      last_time = mv.log_time;
    });
    start(topic);
    return true;
  }

 private:
  struct Ends {
    std::vector<std::uint8_t> first, last;
    std::uint64_t first_time = 0, last_time = 0;
    bool seen = false;
  };

  [[noreturn]] void fail_at(std::uint64_t offset, const std::string& what) const {
    throw InputError("file '" + file_.name() + "', offset " + std::to_string(offset) + ": " + what);
  }

  void add_topic(const Channel& ch) {
    auto it = std::find_if(topics_.begin(), topics_.end(),
                           [&](const Topic& t) { return t.name == ch.topic; });
    if (it == topics_.end()) {
      Topic t;
      t.name = ch.topic;
      t.message_encoding = ch.message_encoding;
      if (const auto s = schemas_.find(ch.schema_id); s != schemas_.end()) {
        t.type = s->second.name;
        t.schema_encoding = s->second.encoding;
        t.schema = s->second.data;
        t.schema_where = "schema record id " + std::to_string(ch.schema_id);
      }
      topics_.push_back(std::move(t));
      it = topics_.end() - 1;
    }
    if (const auto c = counts_.find(ch.id); c != counts_.end()) it->count += c->second;
  }

  void on_record(const RecordView& r, std::uint64_t file_offset) {
    try {
      if (r.opcode == kSchema) {
        Schema s = parse_schema(r.content);
        if (s.id != 0) schemas_.insert_or_assign(s.id, std::move(s));
      } else if (r.opcode == kChannel) {
        Channel c = parse_channel(r.content);
        channels_.insert_or_assign(c.id, std::move(c));
      }
    } catch (const RecordError& e) {
      fail_at(file_offset, "record " + hex_opcode(r.opcode) + ": " + e.what());
    }
  }

  /// The summary section through the footer; false when there is none to use (no footer: a
  /// truncated file; no chunk indexes or statistics: an unindexed file).
  bool read_summary() {
    const std::uint64_t n = file_.size();
    constexpr std::uint64_t kFooterRecord = 1 + 8 + 20;
    if (n < 8 + 8 + kFooterRecord) return false;
    std::vector<std::uint8_t> tail;
    file_.read(n - 8 - kFooterRecord, static_cast<std::size_t>(kFooterRecord + 8), tail);
    if (!std::equal(tail.end() - 8, tail.end(), kMagic)) return false;
    if (tail[0] != kFooter) return false;
    const std::uint64_t footer_at = n - 8 - kFooterRecord;
    const Footer footer = parse_footer(std::span<const std::uint8_t>(tail).subspan(9, 20));
    if (footer.summary_start == 0) return false;
    if (footer.summary_start < 8 || footer.summary_start > footer_at) {
      fail_at(footer_at, "footer summary_start " + std::to_string(footer.summary_start) +
                             " is outside the file's data");
    }
    std::vector<std::uint8_t> summary;
    file_.read(footer.summary_start, static_cast<std::size_t>(footer_at - footer.summary_start), summary);
    RecordIterator it(summary);
    RecordView r;
    bool have_stats = false;
    while (it.next(r)) {
      const std::uint64_t at = footer.summary_start + r.offset;
      try {
        if (r.opcode == kChunkIndex) {
          chunks_.push_back(parse_chunk_index(r.content));
        } else if (r.opcode == kStatistics) {
          counts_ = parse_statistics_counts(r.content);
          have_stats = true;
        } else {
          on_record(r, at);
        }
      } catch (const RecordError& e) {
        fail_at(at, "summary record " + hex_opcode(r.opcode) + ": " + e.what());
      }
    }
    if (it.truncated()) {
      fail_at(footer.summary_start + it.pos(), "summary section ends inside a record");
    }
    if (!have_stats || (chunks_.empty() && !counts_.empty())) {
      // Unusable as an index (messages outside chunks, or no counts): stream instead.
      chunks_.clear();
      counts_.clear();
      schemas_.clear();
      channels_.clear();
      return false;
    }
    for (const ChunkIndex& c : chunks_) {
      if (c.chunk_offset < 8 || c.chunk_length > n || c.chunk_offset > n - c.chunk_length) {
        fail_at(c.chunk_offset, "chunk index points past the end of the file (chunk of " +
                                    std::to_string(c.chunk_length) + " bytes)");
      }
    }
    std::stable_sort(chunks_.begin(), chunks_.end(), [](const ChunkIndex& a, const ChunkIndex& b) {
      return a.start_time != b.start_time ? a.start_time < b.start_time
                                          : a.chunk_offset < b.chunk_offset;
    });
    indexed_ = true;
    return true;
  }

  /// Streaming pass at open: schemas, channels, message counts and each topic's first and last
  /// message, stopping at the data end or at a cut.
  void scan() {
    start("");
    scanning_ = true;
    MessageView v;
    while (next_message(v)) {
      ++counts_[v.channel_id];
      const auto ch = channels_.find(v.channel_id);
      if (ch == channels_.end()) {
        fail_at(record_file_offset(), "message on channel " + std::to_string(v.channel_id) +
                                          ", which no channel record declared before it");
      }
      Ends& e = ends_[ch->second.topic];
      if (!e.seen) {
        e.first.assign(v.data.begin(), v.data.end());
        e.first_time = v.log_time;
        e.seen = true;
      }
      e.last.assign(v.data.begin(), v.data.end());
      e.last_time = v.log_time;
    }
    scanning_ = false;
  }

  [[nodiscard]] std::uint64_t record_file_offset() const {
    return in_chunk_ ? chunk_offset_ : record_offset_;
  }

  std::vector<const ChunkIndex*> chunks_with_topic() const {
    std::vector<const ChunkIndex*> out;
    for (const ChunkIndex& c : chunks_) {
      if (c.message_index_offsets.empty()) {  // written without message indexes: may hold any
        out.push_back(&c);
        continue;
      }
      for (const auto& [id, off] : c.message_index_offsets) {
        if (wanted_.count(id)) {
          out.push_back(&c);
          break;
        }
      }
    }
    return out;
  }

  /// Reads and decompresses the chunk record at `offset` (length `length`, 0 = read its header).
  void load_chunk(std::uint64_t offset, std::uint64_t length, bool partial_ok) {
    chunk_offset_ = offset;
    file_.read(offset, static_cast<std::size_t>(length), raw_);
    bool partial = raw_.size() < length;
    if (raw_.size() < 9 || raw_[0] != kChunk) {
      if (partial && partial_ok) {
        cut(offset, "inside a chunk record's header");
        in_chunk_ = false;
        done_ = true;
        return;
      }
      fail_at(offset, "expected a chunk record (opcode 0x06) here");
    }
    const auto content = std::span<const std::uint8_t>(raw_).subspan(9);
    ChunkHeader h;
    try {
      h = parse_chunk(content, partial);
      decompress(h, chunk_, partial);
    } catch (const RecordError& e) {
      if (partial && partial_ok) {
        cut(offset, "inside a chunk record");
        in_chunk_ = false;
        done_ = true;
        return;
      }
      fail_at(offset, std::string("chunk: ") + e.what());
    }
    if (partial) cut(offset, "inside a chunk record: its complete messages were read");
    chunk_it_ = RecordIterator(chunk_);
    chunk_partial_ = partial;
    in_chunk_ = true;
  }

  template <typename F>
  void read_chunk(const ChunkIndex& c, F&& each) {
    load_chunk(c.chunk_offset, c.chunk_length, false);
    RecordView r;
    while (chunk_it_.next(r)) {
      if (r.opcode != kMessage) continue;
      MessageView v = parse_in_chunk(r);
      if (wanted_.count(v.channel_id)) each(v);
    }
    in_chunk_ = false;
  }

  MessageView parse_in_chunk(const RecordView& r) {
    record_offset_ = r.offset;
    try {
      return parse_message(r.content);
    } catch (const RecordError& e) {
      fail_at(chunk_offset_, "message record at byte " + std::to_string(r.offset) +
                                 " of the chunk's records: " + e.what());
    }
  }

  void cut(std::uint64_t offset, const std::string& where) {
    if (!scanning_) return;  // said once, at open
    warnings_.push_back("file '" + file_.name() + "': truncated at byte " +
                        std::to_string(file_.size()) + " " + where + " at offset " +
                        std::to_string(offset) +
                        " (no summary: was the recording interrupted?); reading the complete "
                        "messages before the cut");
  }

  bool next_message(MessageView& v) {
    while (!done_) {
      if (in_chunk_) {
        RecordView r;
        if (chunk_it_.next(r)) {
          if (r.opcode == kMessage) {
            v = parse_in_chunk(r);
            if (scanning_ || wanted_.count(v.channel_id)) return true;
          } else {
            on_record(r, chunk_offset_);
          }
          continue;
        }
        if (chunk_it_.truncated() && !chunk_partial_) {
          fail_at(chunk_offset_, "chunk records end inside a record at byte " +
                                     std::to_string(chunk_it_.pos()));
        }
        in_chunk_ = false;
        if (chunk_partial_) done_ = true;
        continue;
      }
      if (indexed_) {
        const std::vector<const ChunkIndex*> with = chunks_with_topic();
        // Chunk indexes are few (one per chunk): recomputing the list keeps no extra state.
        if (next_index_ >= with.size()) return false;
        const ChunkIndex& c = *with[next_index_++];
        load_chunk(c.chunk_offset, c.chunk_length, false);
        continue;
      }
      const TopLevel t = next_top_level(v);
      if (t == TopLevel::end) return false;
      if (t == TopLevel::message && (scanning_ || wanted_.count(v.channel_id))) return true;
    }
    return false;
  }

  enum class TopLevel { end, message, chunk };
  /// Streaming: the next top-level record; a message is returned, a chunk entered.
  TopLevel next_top_level(MessageView& v) {
    while (true) {
      const std::uint64_t at = pos_;
      if (at >= file_.size()) {
        cut(at, "at a record boundary");
        done_ = true;
        return TopLevel::end;
      }
      if (file_.read(at, 9, head_) < 9) {
        cut(at, "inside a record header");
        done_ = true;
        return TopLevel::end;
      }
      const std::uint8_t op = head_[0];
      std::uint64_t len = 0;
      for (int i = 0; i < 8; ++i) len |= static_cast<std::uint64_t>(head_[1 + static_cast<std::size_t>(i)]) << (8 * i);
      if (op == kFooter || op == kDataEnd) {
        done_ = true;
        return TopLevel::end;
      }
      const bool cut_here = len > file_.size() - at - 9;
      if (op == kChunk) {
        if (len > kMaxChunkBytes + 1024 && !cut_here) {
          fail_at(at, "chunk record of " + std::to_string(len) + " bytes exceeds the reader's limit");
        }
        pos_ = cut_here ? file_.size() : at + 9 + len;
        // The declared length: a short read then tells load_chunk the record was cut.
        load_chunk(at, 9 + std::min<std::uint64_t>(len, kMaxChunkBytes + 1024), true);
        return in_chunk_ ? TopLevel::chunk : TopLevel::end;
      }
      if (cut_here) {
        cut(at, "inside a record (opcode " + hex_opcode(op) + ")");
        done_ = true;
        return TopLevel::end;
      }
      pos_ = at + 9 + len;
      if (op != kMessage && op != kSchema && op != kChannel) continue;  // not needed
      if (len > (std::uint64_t{1} << 30)) fail_at(at, "record of " + std::to_string(len) + " bytes is too large");
      file_.read(at + 9, static_cast<std::size_t>(len), record_);
      RecordView r{op, record_, 0};
      if (op != kMessage) {
        on_record(r, at);
        continue;
      }
      record_offset_ = at;
      try {
        v = parse_message(record_);
      } catch (const RecordError& e) {
        fail_at(at, std::string("message record: ") + e.what());
      }
      return TopLevel::message;
    }
  }

  File file_;
  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::map<std::uint16_t, std::uint64_t> counts_;
  std::map<std::string, Ends> ends_;
  std::vector<ChunkIndex> chunks_;
  std::vector<Topic> topics_;
  std::vector<std::string> warnings_;
  std::set<std::uint16_t> wanted_;
  bool indexed_ = false;
  bool scanning_ = false;
  // Reading position.
  std::size_t next_index_ = 0;
  std::uint64_t pos_ = 8;
  bool in_chunk_ = false;
  bool chunk_partial_ = false;
  bool done_ = false;
  std::uint64_t chunk_offset_ = 0;
  std::size_t record_offset_ = 0;
  RecordIterator chunk_it_{{}};
  std::vector<std::uint8_t> raw_, chunk_, head_, record_;
};

}  // namespace

std::unique_ptr<Source> open_mcap(const fs::path& file) { return std::make_unique<McapSource>(file); }

}  // namespace dteach::log::detail::bag
