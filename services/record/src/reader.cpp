// McapReader (see reader.hpp): summary-based indexing of complete files, a record-by-record
// scan of files without (valid) summary, chunk decompression with CRC checks, log-time merge.
#include "marc/record/reader.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <queue>
#include <set>

#include "detail.hpp"

namespace marc::record {

using detail::Buffer;
using detail::Cursor;

namespace {

constexpr std::uint64_t kRecordHead = 9;    // opcode + uint64 length
constexpr std::uint64_t kFooterLen = 29;    // opcode, length, 8 + 8 + 4
constexpr std::uint64_t kMessageHead = 22;  // channel, sequence, log_time, publish_time

std::string op_name(std::uint8_t op) {
  switch (static_cast<Op>(op)) {
    case Op::Header:
      return "Header";
    case Op::Footer:
      return "Footer";
    case Op::Schema:
      return "Schema";
    case Op::Channel:
      return "Channel";
    case Op::Message:
      return "Message";
    case Op::Chunk:
      return "chunk";
    case Op::MessageIndex:
      return "Message Index";
    case Op::ChunkIndex:
      return "Chunk Index";
    case Op::Attachment:
      return "Attachment";
    case Op::AttachmentIndex:
      return "Attachment Index";
    case Op::Statistics:
      return "Statistics";
    case Op::Metadata:
      return "Metadata";
    case Op::MetadataIndex:
      return "Metadata Index";
    case Op::SummaryOffset:
      return "Summary Offset";
    case Op::DataEnd:
      return "Data End";
  }
  return "record of opcode " + std::to_string(op);
}

std::string hex32(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%08x", v);
  return b;
}

Schema parse_schema(Cursor& c) {
  Schema s;
  s.id = c.u16();
  s.name = c.string();
  s.encoding = c.string();
  const auto n = c.u32();
  const auto b = c.bytes(n);
  s.data.assign(reinterpret_cast<const char*>(b.data()), b.size());
  return s;
}

Channel parse_channel(Cursor& c) {
  Channel ch;
  ch.id = c.u16();
  ch.schema_id = c.u16();
  ch.topic = c.string();
  ch.message_encoding = c.string();
  ch.metadata = c.string_map();
  return ch;
}

Metadata parse_metadata(Cursor& c) {
  Metadata m;
  m.name = c.string();
  m.entries = c.string_map();
  return m;
}

/// The Chunk record's fields up to its records; the cursor is left at the records.
bool parse_chunk_head(Cursor& c, ChunkInfo& info) {
  info.index.message_start_time = c.u64();
  info.index.message_end_time = c.u64();
  info.index.uncompressed_size = c.u64();
  info.uncompressed_crc = c.u32();
  info.index.compression = c.string();
  info.index.compressed_size = c.u64();
  return c.ok() && info.index.compressed_size <= c.left();
}

}  // namespace

struct McapReader::Impl {
  std::filesystem::path path;
  ReadOptions options;
  int fd = -1;
  const unsigned char* data = nullptr;
  std::uint64_t size = 0;

  Header header;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<Metadata> metadata;
  std::vector<ChunkInfo> chunks;
  std::vector<bool> damaged;         // per chunk: known bad, skipped
  std::vector<std::uint64_t> loose;  // offsets of Message records outside chunks
  Statistics stats;
  bool has_summary = false;
  std::optional<Statistics> summary_stats;  // a summary too incomplete to index by: its Statistics
  std::optional<Truncation> truncation;
  std::vector<std::string> problems;

  ~Impl() {
    if (data != nullptr) ::munmap(const_cast<unsigned char*>(data), size);
    if (fd >= 0) ::close(fd);
  }

  std::string name() const { return path.string(); }

  void problem(const std::string& what) {
    std::string line = name() + ": " + what;
    if (std::find(problems.begin(), problems.end(), line) == problems.end()) {
      problems.push_back(std::move(line));
    }
  }

  void open_file() {
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) throw Error(name() + ": cannot open: " + std::strerror(errno));
    struct stat st {};
    if (::fstat(fd, &st) != 0) throw Error(name() + ": cannot stat: " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) throw Error(name() + ": not a regular file");
    size = static_cast<std::uint64_t>(st.st_size);
    if (size > 0) {
      void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
      if (m == MAP_FAILED) throw Error(name() + ": cannot map: " + std::strerror(errno));
      data = static_cast<const unsigned char*>(m);
      ::madvise(m, size, MADV_SEQUENTIAL);
    }
    if (size < sizeof kMagic) {
      if (size > 0 && std::memcmp(data, kMagic, size) == 0) {
        throw Error(name() + ": cut inside the leading magic (" + std::to_string(size) +
                    " bytes): not a readable MCAP file");
      }
      throw Error(name() + " is not an MCAP file (" + (size == 0 ? std::string("empty") : std::string("bad magic")) +
                  ")");
    }
    if (std::memcmp(data, kMagic, sizeof kMagic) != 0) {
      throw Error(name() + " is not an MCAP file (bad magic)");
    }
  }

  /// Content of the record at `pos` if it is complete, else nullopt.
  struct Rec {
    std::uint8_t op;
    std::uint64_t pos, len;  // record start, content length
    const unsigned char* content;
  };
  std::optional<Rec> record_at(std::uint64_t pos) const {
    if (pos > size || size - pos < kRecordHead) return std::nullopt;
    const std::uint64_t len = detail::get_le<std::uint64_t>(data + pos + 1);
    if (len > size - pos - kRecordHead) return std::nullopt;
    return Rec{data[pos], pos, len, data + pos + kRecordHead};
  }

  bool read_header() {
    const auto r = record_at(8);
    if (!r || r->op != static_cast<std::uint8_t>(Op::Header)) return false;
    Cursor c(r->content, r->len);
    header.profile = c.string();
    header.library = c.string();
    return c.ok();
  }

  // ---- summary ------------------------------------------------------------------------
  bool read_summary() {
    if (size < 8 + kFooterLen + 8) return false;
    if (std::memcmp(data + size - 8, kMagic, 8) != 0) return false;
    const std::uint64_t fpos = size - 8 - kFooterLen;
    if (data[fpos] != static_cast<std::uint8_t>(Op::Footer) || detail::get_le<std::uint64_t>(data + fpos + 1) != 20) {
      return false;
    }
    const std::uint64_t summary_start = detail::get_le<std::uint64_t>(data + fpos + 9);
    const std::uint32_t summary_crc = detail::get_le<std::uint32_t>(data + fpos + 25);
    if (summary_start == 0) return false;  // a complete file without summary: scan it
    if (summary_start < 8 || summary_start > fpos) {
      problem("footer's summary_start " + std::to_string(summary_start) +
              " is outside the file; scanning the data section");
      return false;
    }
    if (summary_crc != 0) {
      const std::uint32_t crc = crc32(data + summary_start, fpos + 25 - summary_start);
      if (crc != summary_crc) {
        problem("summary CRC mismatch (stored " + hex32(summary_crc) + ", computed " + hex32(crc) +
                "); scanning the data section");
        return false;
      }
    }
    std::map<std::uint16_t, Schema> sc;
    std::map<std::uint16_t, Channel> ch;
    std::vector<ChunkInfo> ck;
    std::vector<MetadataIndex> mi;
    Statistics st;
    bool have_stats = false;
    for (std::uint64_t pos = summary_start; pos < fpos;) {
      const auto r = record_at(pos);
      if (!r || r->pos + kRecordHead + r->len > fpos) {
        problem("malformed summary record at byte " + std::to_string(pos) + "; scanning the data section");
        return false;
      }
      Cursor c(r->content, r->len);
      switch (static_cast<Op>(r->op)) {
        case Op::Schema: {
          auto s = parse_schema(c);
          if (s.id != 0) sc[s.id] = std::move(s);
          break;
        }
        case Op::Channel: {
          auto x = parse_channel(c);
          ch[x.id] = std::move(x);
          break;
        }
        case Op::Statistics:
          st.message_count = c.u64();
          st.schema_count = c.u16();
          st.channel_count = c.u32();
          st.attachment_count = c.u32();
          st.metadata_count = c.u32();
          st.chunk_count = c.u32();
          st.message_start_time = c.u64();
          st.message_end_time = c.u64();
          st.channel_message_counts = c.u16_map<std::uint64_t>();
          have_stats = true;
          break;
        case Op::ChunkIndex: {
          ChunkInfo info;
          auto& x = info.index;
          x.message_start_time = c.u64();
          x.message_end_time = c.u64();
          x.chunk_start_offset = c.u64();
          x.chunk_length = c.u64();
          x.message_index_offsets = c.u16_map<std::uint64_t>();
          x.message_index_length = c.u64();
          x.compression = c.string();
          x.compressed_size = c.u64();
          x.uncompressed_size = c.u64();
          ck.push_back(std::move(info));
          break;
        }
        case Op::MetadataIndex: {
          MetadataIndex m;
          m.offset = c.u64();
          m.length = c.u64();
          m.name = c.string();
          mi.push_back(std::move(m));
          break;
        }
        default:
          break;  // SummaryOffset, AttachmentIndex, unknown: not needed
      }
      if (!c.ok()) {
        problem("malformed summary " + op_name(r->op) + " record at byte " + std::to_string(pos) +
                "; scanning the data section");
        return false;
      }
      pos += kRecordHead + r->len;
    }
    // Locate each chunk's records (its header is small; the records stay untouched).
    for (auto& info : ck) {
      const auto r = record_at(info.index.chunk_start_offset);
      ChunkInfo head;
      bool ok = r && r->op == static_cast<std::uint8_t>(Op::Chunk);
      if (ok) {
        Cursor c(r->content, r->len);
        ok = parse_chunk_head(c, head);
        info.uncompressed_crc = head.uncompressed_crc;
        info.records_offset = static_cast<std::uint64_t>(c.pos() - data);
        info.index.compressed_size = head.index.compressed_size;
        info.index.uncompressed_size = head.index.uncompressed_size;
        info.index.compression = head.index.compression;
      }
      if (!ok) {
        problem("chunk index points at byte " + std::to_string(info.index.chunk_start_offset) +
                ", where there is no chunk; scanning the data section");
        return false;
      }
    }
    for (const auto& m : mi) {
      const auto r = record_at(m.offset);
      if (!r || r->op != static_cast<std::uint8_t>(Op::Metadata)) {
        problem("metadata index points at byte " + std::to_string(m.offset) + ", where there is no Metadata record");
        continue;
      }
      Cursor c(r->content, r->len);
      auto md = parse_metadata(c);
      if (c.ok()) metadata.push_back(std::move(md));
    }
    std::sort(ck.begin(), ck.end(), [](const ChunkInfo& a, const ChunkInfo& b) {
      return a.index.chunk_start_offset < b.index.chunk_start_offset;
    });
    // A summary is an index only when it holds what reading needs: a chunk index for every
    // chunk (none can list a message outside chunks), every channel and schema (writers may
    // leave them in the data section only) and the metadata indexes. The MCAP conformance inputs
    // without `chx`, `rch`, `rsh` or `mdx` have a summary without them: read through it, their
    // messages, channels or metadata were missing. Such a file is scanned; its Statistics
    // record, the file's own, is kept.
    const bool messages = have_stats ? st.message_count > 0 : true;
    bool complete =
        (!messages || !ck.empty()) && (!have_stats || st.chunk_count == ck.size()) && (!messages || !ch.empty());
    for (const auto& [id, c] : ch) complete = complete && (c.schema_id == 0 || sc.count(c.schema_id) != 0);
    if (have_stats && (st.channel_count != ch.size() || st.metadata_count != mi.size())) complete = false;
    if (!complete) {
      if (have_stats) summary_stats = st;
      return false;
    }
    schemas = std::move(sc);
    channels = std::move(ch);
    chunks = std::move(ck);
    damaged.assign(chunks.size(), false);
    if (have_stats) {
      stats = st;
    } else {
      stats = {};
      stats.chunk_count = static_cast<std::uint32_t>(chunks.size());
      stats.schema_count = static_cast<std::uint16_t>(schemas.size());
      stats.channel_count = static_cast<std::uint32_t>(channels.size());
      stats.metadata_count = static_cast<std::uint32_t>(metadata.size());
    }
    has_summary = true;
    return true;
  }

  // ---- chunks ---------------------------------------------------------------------------
  /// Decompresses chunk `i` into `out` and checks its CRC; false (with a problem) if damaged.
  bool load_chunk(std::size_t i, Buffer& out) {
    if (damaged[i]) return false;
    const ChunkInfo& info = chunks[i];
    const auto& x = info.index;
    const std::string where = "chunk at byte " + std::to_string(x.chunk_start_offset);
    auto fail = [&](const std::string& why) {
      damaged[i] = true;
      problem(where + ": " + why + "; its messages are skipped");
      return false;
    };
    if (info.records_offset > size || x.compressed_size > size - info.records_offset) {
      return fail("records outside the file");
    }
    if (x.uncompressed_size > (std::uint64_t{1} << 34)) {
      return fail("implausible uncompressed size " + std::to_string(x.uncompressed_size));
    }
    out.resize(x.uncompressed_size);
    const std::string err = detail::decompress(
        x.compression, {data + info.records_offset, static_cast<std::size_t>(x.compressed_size)}, out);
    if (!err.empty()) return fail(err);
    if (options.check_crc && info.uncompressed_crc != 0) {
      const std::uint32_t crc = crc32(out.data(), out.size());
      if (crc != info.uncompressed_crc) {
        return fail("CRC mismatch (stored " + hex32(info.uncompressed_crc) + ", computed " + hex32(crc) + ")");
      }
    }
    return true;
  }

  /// Calls `on_message(view, inner_offset)` for each Message of a decompressed chunk and
  /// registers Schema / Channel records found in it. Returns false if its records are malformed.
  template <typename F>
  bool parse_chunk_records(std::size_t i, const Buffer& buf, F&& on_message) {
    std::uint64_t pos = 0;
    while (pos < buf.size()) {
      if (buf.size() - pos < kRecordHead) break;
      const std::uint8_t op = buf[pos];
      const std::uint64_t len = detail::get_le<std::uint64_t>(buf.data() + pos + 1);
      if (len > buf.size() - pos - kRecordHead) break;
      const unsigned char* p = buf.data() + pos + kRecordHead;
      Cursor c(p, len);
      if (op == static_cast<std::uint8_t>(Op::Message)) {
        if (len < kMessageHead) break;
        MessageView v;
        v.channel_id = c.u16();
        v.sequence = c.u32();
        v.log_time = c.u64();
        v.publish_time = c.u64();
        v.data = {reinterpret_cast<const std::byte*>(p + kMessageHead), static_cast<std::size_t>(len - kMessageHead)};
        on_message(v, pos);
      } else if (op == static_cast<std::uint8_t>(Op::Schema)) {
        auto s = parse_schema(c);
        if (c.ok() && s.id != 0) schemas.try_emplace(s.id, std::move(s));
      } else if (op == static_cast<std::uint8_t>(Op::Channel)) {
        auto ch = parse_channel(c);
        if (c.ok()) channels.try_emplace(ch.id, std::move(ch));
      }
      pos += kRecordHead + len;
    }
    if (pos != buf.size()) {
      problem("chunk at byte " + std::to_string(chunks[i].index.chunk_start_offset) + ": malformed record at offset " +
              std::to_string(pos) + " of its records; the rest of the chunk is skipped");
      return false;
    }
    return true;
  }

  void resolve(MessageView& v) const {
    const auto c = channels.find(v.channel_id);
    v.channel = c == channels.end() ? nullptr : &c->second;
    v.schema = nullptr;
    if (v.channel != nullptr && v.channel->schema_id != 0) {
      const auto s = schemas.find(v.channel->schema_id);
      if (s != schemas.end()) v.schema = &s->second;
    }
  }

  MessageView loose_view(std::uint64_t off) const {
    const auto r = *record_at(off);
    Cursor c(r.content, r.len);
    MessageView v;
    v.channel_id = c.u16();
    v.sequence = c.u32();
    v.log_time = c.u64();
    v.publish_time = c.u64();
    v.data = {reinterpret_cast<const std::byte*>(r.content + kMessageHead),
              static_cast<std::size_t>(r.len - kMessageHead)};
    return v;
  }

  // ---- scan -----------------------------------------------------------------------------
  void count_message(const MessageView& v) {
    if (stats.message_count == 0) {
      stats.message_start_time = stats.message_end_time = v.log_time;
    } else {
      stats.message_start_time = std::min(stats.message_start_time, v.log_time);
      stats.message_end_time = std::max(stats.message_end_time, v.log_time);
    }
    ++stats.message_count;
    ++stats.channel_message_counts[v.channel_id];
  }

  void scan(bool footer_ok) {
    schemas.clear();
    channels.clear();
    metadata.clear();
    chunks.clear();
    damaged.clear();
    loose.clear();
    stats = {};
    has_summary = false;
    std::set<std::uint16_t> schema_ids;
    std::uint64_t pos = sizeof kMagic;
    bool data_end = false;
    Buffer buf;
    auto stop = [&](std::string why) { truncation = Truncation{pos, std::move(why)}; };
    for (;;) {
      if (pos == size) {
        stop("file ends at byte " + std::to_string(size) +
             " after a complete record, without Data End, summary or footer");
        break;
      }
      if (size - pos < kRecordHead) {
        stop("cut inside a record header at byte " + std::to_string(size) + " (the record starts at byte " +
             std::to_string(pos) + ")");
        break;
      }
      const std::uint8_t op = data[pos];
      if (op == 0) {
        stop("invalid opcode 0x00 at byte " + std::to_string(pos) + " (unwritten or zeroed data)");
        break;
      }
      const auto r = record_at(pos);
      if (!r) {
        stop("cut inside a " + op_name(op) + " at byte " + std::to_string(size) + " (the record starts at byte " +
             std::to_string(pos) + ", " + std::to_string(detail::get_le<std::uint64_t>(data + pos + 1) + kRecordHead) +
             " bytes long)");
        break;
      }
      if (pos == sizeof kMagic && op != static_cast<std::uint8_t>(Op::Header)) {
        problem("the first record is not a Header");
      }
      Cursor c(r->content, r->len);
      bool bad = false;
      switch (static_cast<Op>(op)) {
        case Op::Schema: {
          auto s = parse_schema(c);
          bad = !c.ok();
          if (!bad && s.id != 0) {
            schema_ids.insert(s.id);
            schemas.try_emplace(s.id, std::move(s));
          }
          break;
        }
        case Op::Channel: {
          auto ch = parse_channel(c);
          bad = !c.ok();
          if (!bad) channels.try_emplace(ch.id, std::move(ch));
          break;
        }
        case Op::Message:
          bad = r->len < kMessageHead;
          if (!bad) {
            loose.push_back(pos);
            count_message(loose_view(pos));
          }
          break;
        case Op::Chunk: {
          ChunkInfo info;
          bad = !parse_chunk_head(c, info);
          if (bad) break;
          info.index.chunk_start_offset = pos;
          info.index.chunk_length = kRecordHead + r->len;
          info.records_offset = static_cast<std::uint64_t>(c.pos() - data);
          chunks.push_back(std::move(info));
          damaged.push_back(false);
          ++stats.chunk_count;
          const std::size_t i = chunks.size() - 1;
          if (load_chunk(i, buf)) {
            const auto before = schemas.size();
            parse_chunk_records(i, buf, [&](const MessageView& v, std::uint64_t) { count_message(v); });
            if (schemas.size() != before) {
              for (const auto& [id, s] : schemas) schema_ids.insert(id);
            }
          }
          break;
        }
        case Op::Metadata: {
          auto m = parse_metadata(c);
          bad = !c.ok();
          if (!bad) metadata.push_back(std::move(m));
          break;
        }
        case Op::Attachment:
          ++stats.attachment_count;
          break;
        case Op::DataEnd:
        case Op::Footer:  // no Data End: a footer also ends the data
          data_end = true;
          break;
        default:
          break;  // Header, MessageIndex, summary records, unknown opcodes
      }
      if (bad) problem("malformed " + op_name(op) + " record at byte " + std::to_string(pos));
      pos += kRecordHead + r->len;
      if (data_end) break;
    }
    if (data_end && !footer_ok) {
      truncation = Truncation{pos, "cut after the data section at byte " + std::to_string(size) +
                                       " (summary or footer missing): all data recovered"};
    } else if (data_end) {
      truncation.reset();
    }
    stats.schema_count = static_cast<std::uint16_t>(schema_ids.size());
    stats.channel_count = static_cast<std::uint32_t>(channels.size());
    stats.metadata_count = static_cast<std::uint32_t>(metadata.size());
  }

  bool footer_present() const {
    if (size < 8 + kFooterLen + 8) return false;
    const std::uint64_t fpos = size - 8 - kFooterLen;
    return std::memcmp(data + size - 8, kMagic, 8) == 0 && data[fpos] == static_cast<std::uint8_t>(Op::Footer) &&
           detail::get_le<std::uint64_t>(data + fpos + 1) == 20;
  }

  void index() {
    if (!read_header()) {
      // scan() reports the cut or the malformed start.
    }
    if (!read_summary()) {
      scan(footer_present());
      if (summary_stats) stats = *summary_stats;
    }
  }

  // ---- iteration ------------------------------------------------------------------------
  std::uint64_t for_each_file_order(const std::function<bool(const MessageView&)>& fn) {
    std::uint64_t n = 0;
    std::size_t li = 0;
    Buffer buf;
    bool go = true;
    auto flush_loose = [&](std::uint64_t before) {
      for (; go && li < loose.size() && loose[li] < before; ++li) {
        auto v = loose_view(loose[li]);
        resolve(v);
        ++n;
        go = fn(v);
      }
    };
    for (std::size_t i = 0; go && i < chunks.size(); ++i) {
      flush_loose(chunks[i].index.chunk_start_offset);
      if (!go || !load_chunk(i, buf)) continue;
      std::vector<MessageView> views;
      parse_chunk_records(i, buf, [&](const MessageView& v, std::uint64_t) { views.push_back(v); });
      for (auto& v : views) {
        resolve(v);
        ++n;
        if (!(go = fn(v))) break;
      }
    }
    flush_loose(~std::uint64_t{0});
    return n;
  }

  std::uint64_t for_each_log_time(const std::function<bool(const MessageView&)>& fn) {
    struct Loaded {
      Buffer buf;
      std::size_t pending = 0;
    };
    struct Item {
      std::uint64_t log_time, file_pos, inner;
      MessageView view;
      std::size_t slot;  // index into `loaded`, or npos for a loose message
    };
    constexpr std::size_t kNone = ~std::size_t{0};
    auto later = [](const Item& a, const Item& b) {
      if (a.log_time != b.log_time) return a.log_time > b.log_time;
      if (a.file_pos != b.file_pos) return a.file_pos > b.file_pos;
      return a.inner > b.inner;
    };
    std::priority_queue<Item, std::vector<Item>, decltype(later)> heap(later);
    std::vector<std::unique_ptr<Loaded>> loaded;
    std::vector<std::size_t> free_slots;

    std::vector<std::size_t> order(chunks.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return chunks[a].index.message_start_time < chunks[b].index.message_start_time;
    });
    for (const auto off : loose) {
      const auto v = loose_view(off);
      heap.push(Item{v.log_time, off, 0, v, kNone});
    }
    std::size_t next = 0;
    std::uint64_t n = 0;
    while (true) {
      // Load every chunk that may hold a message earlier than the heap's top.
      while (next < order.size() &&
             (heap.empty() || chunks[order[next]].index.message_start_time <= heap.top().log_time)) {
        const std::size_t i = order[next++];
        std::size_t slot;
        if (!free_slots.empty()) {
          slot = free_slots.back();
          free_slots.pop_back();
        } else {
          slot = loaded.size();
          loaded.push_back(std::make_unique<Loaded>());
        }
        auto& l = *loaded[slot];
        if (!load_chunk(i, l.buf)) {
          free_slots.push_back(slot);
          continue;
        }
        l.pending = 0;
        const std::uint64_t fp = chunks[i].index.chunk_start_offset;
        parse_chunk_records(i, l.buf, [&](const MessageView& v, std::uint64_t inner) {
          heap.push(Item{v.log_time, fp, inner, v, slot});
          ++l.pending;
        });
        if (l.pending == 0) free_slots.push_back(slot);
      }
      if (heap.empty()) break;
      Item top = heap.top();
      heap.pop();
      resolve(top.view);
      ++n;
      const bool go = fn(top.view);
      if (top.slot != kNone && --loaded[top.slot]->pending == 0) {
        free_slots.push_back(top.slot);  // its buffer is reused by the next chunk
      }
      if (!go) break;
    }
    return n;
  }
};

McapReader::McapReader(const std::filesystem::path& path, ReadOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->options = options;
  impl_->open_file();
  impl_->index();
}

McapReader::~McapReader() = default;
McapReader::McapReader(McapReader&&) noexcept = default;
McapReader& McapReader::operator=(McapReader&&) noexcept = default;

const std::filesystem::path& McapReader::path() const { return impl_->path; }
std::uint64_t McapReader::file_size() const { return impl_->size; }
const Header& McapReader::header() const { return impl_->header; }
const std::map<std::uint16_t, Schema>& McapReader::schemas() const { return impl_->schemas; }
const std::map<std::uint16_t, Channel>& McapReader::channels() const { return impl_->channels; }
const std::vector<Metadata>& McapReader::metadata() const { return impl_->metadata; }
const std::vector<ChunkInfo>& McapReader::chunks() const { return impl_->chunks; }
const Statistics& McapReader::statistics() const { return impl_->stats; }
bool McapReader::has_summary() const { return impl_->has_summary; }
bool McapReader::truncated() const { return impl_->truncation.has_value(); }
const std::optional<Truncation>& McapReader::truncation() const { return impl_->truncation; }
const std::vector<std::string>& McapReader::problems() const { return impl_->problems; }

std::uint64_t McapReader::for_each_message(const std::function<bool(const MessageView&)>& fn, ReadOrder order) {
  return order == ReadOrder::File ? impl_->for_each_file_order(fn) : impl_->for_each_log_time(fn);
}

std::vector<std::string> McapReader::verify() {
  const std::size_t before = impl_->problems.size();
  Buffer buf;
  for (std::size_t i = 0; i < impl_->chunks.size(); ++i) {
    if (impl_->load_chunk(i, buf)) {
      impl_->parse_chunk_records(i, buf, [](const MessageView&, std::uint64_t) {});
    }
  }
  return {impl_->problems.begin() + static_cast<std::ptrdiff_t>(before), impl_->problems.end()};
}

}  // namespace marc::record
