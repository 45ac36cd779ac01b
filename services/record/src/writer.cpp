// McapWriter / SplittingWriter (see writer.hpp; the layout is described in docs/recording.md).
#include "marc/record/writer.hpp"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

#include "detail.hpp"

#ifndef MARC_RECORD_VERSION
#define MARC_RECORD_VERSION "unknown"
#endif

namespace marc::record {

using detail::Buffer;

struct McapWriter::Impl {
  std::filesystem::path path;
  WriterOptions options;
  int fd = -1;
  std::uint64_t offset = 0;    // bytes handed to the OS
  std::uint32_t data_crc = 0;  // CRC of everything written (the data section until DataEnd)

  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<std::int32_t> channel_slot;  // channel id -> index in `index` (-1: unknown)
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  Statistics stats;
  std::uint64_t messages_flushed = 0;

  // The open chunk.
  Buffer chunk;  // uncompressed records
  std::uint64_t chunk_start = 0, chunk_end = 0;
  std::uint64_t chunk_messages = 0;
  std::vector<std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;  // per channel slot
  std::vector<std::uint16_t> chunk_channels;  // slots used in the open chunk, first use order

  std::unique_ptr<detail::Compressor> compressor;
  Buffer out;  // assembled Chunk + MessageIndex records

  [[noreturn]] void io_error(const char* what) const {
    throw Error(path.string() + ": " + what + ": " + std::strerror(errno));
  }

  void write_all(const unsigned char* p, std::size_t n) {
    data_crc = crc32(p, n, data_crc);
    while (n > 0) {
      const ssize_t w = ::write(fd, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        io_error("write failed");
      }
      p += w;
      n -= static_cast<std::size_t>(w);
      offset += static_cast<std::uint64_t>(w);
    }
  }
  void write_all(const Buffer& b) { write_all(b.data(), b.size()); }

  void encode_schema(Buffer& b, const Schema& s) {
    const auto at = detail::begin_record(b, Op::Schema);
    detail::put_u16(b, s.id);
    detail::put_string(b, s.name);
    detail::put_string(b, s.encoding);
    detail::put_string(b, s.data);
    detail::end_record(b, at);
  }
  void encode_channel(Buffer& b, const Channel& c) {
    const auto at = detail::begin_record(b, Op::Channel);
    detail::put_u16(b, c.id);
    detail::put_u16(b, c.schema_id);
    detail::put_string(b, c.topic);
    detail::put_string(b, c.message_encoding);
    detail::put_string_map(b, c.metadata);
    detail::end_record(b, at);
  }

  void require_open() const {
    if (fd < 0) throw Error("McapWriter: no file is open");
  }

  void flush_chunk() {
    if (chunk.empty()) return;
    out.clear();
    const std::uint64_t chunk_offset = offset;
    const auto at = detail::begin_record(out, Op::Chunk);
    detail::put_u64(out, chunk_start);
    detail::put_u64(out, chunk_end);
    detail::put_u64(out, chunk.size());
    detail::put_u32(out, crc32(chunk.data(), chunk.size()));
    detail::put_string(out, compression_name(options.compression));
    const std::size_t size_at = out.size();
    detail::put_u64(out, 0);
    std::string error;
    if (!compressor->compress(chunk, out, error)) {
      throw Error(path.string() + ": compressing a chunk failed: " + error);
    }
    const std::uint64_t compressed = out.size() - size_at - 8;
    for (std::size_t i = 0; i < 8; ++i) {
      out[size_at + i] = static_cast<unsigned char>(compressed >> (8 * i));
    }
    detail::end_record(out, at);

    ChunkIndex ci;
    ci.message_start_time = chunk_start;
    ci.message_end_time = chunk_end;
    ci.chunk_start_offset = chunk_offset;
    ci.chunk_length = out.size();
    ci.compression = std::string(compression_name(options.compression));
    ci.compressed_size = compressed;
    ci.uncompressed_size = chunk.size();

    // One MessageIndex per channel in the chunk, in channel id order, entries by log time.
    std::sort(chunk_channels.begin(), chunk_channels.end(),
              [&](std::uint16_t a, std::uint16_t b) { return channels[a].id < channels[b].id; });
    const std::size_t index_start = out.size();
    for (const std::uint16_t slot : chunk_channels) {
      auto& entries = index[slot];
      if (!std::is_sorted(entries.begin(), entries.end())) {
        std::stable_sort(entries.begin(), entries.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
      }
      ci.message_index_offsets[channels[slot].id] = chunk_offset + out.size();
      const auto mi = detail::begin_record(out, Op::MessageIndex);
      detail::put_u16(out, channels[slot].id);
      detail::put_u32(out, static_cast<std::uint32_t>(entries.size() * 16));
      for (const auto& [t, o] : entries) {
        detail::put_u64(out, t);
        detail::put_u64(out, o);
      }
      detail::end_record(out, mi);
      entries.clear();
    }
    ci.message_index_length = out.size() - index_start;
    write_all(out);  // one write(2): chunk and its indexes reach the OS together

    chunk_indexes.push_back(std::move(ci));
    ++stats.chunk_count;
    messages_flushed += chunk_messages;
    chunk.clear();
    chunk_channels.clear();
    chunk_messages = 0;
    chunk_start = chunk_end = 0;
  }

  void write_summary_and_close() {
    flush_chunk();
    // DataEnd carries the CRC of everything before it.
    Buffer b;
    const auto de = detail::begin_record(b, Op::DataEnd);
    detail::put_u32(b, data_crc);
    detail::end_record(b, de);
    write_all(b);

    const std::uint64_t summary_start = offset;
    Buffer s;
    struct Group {
      Op op;
      std::uint64_t start, length;
    };
    std::vector<Group> groups;
    auto group = [&](Op op, auto&& body) {
      const std::size_t before = s.size();
      body();
      if (s.size() > before) groups.push_back({op, summary_start + before, s.size() - before});
    };
    group(Op::Schema, [&] {
      for (const auto& sc : schemas) encode_schema(s, sc);
    });
    group(Op::Channel, [&] {
      for (const auto& c : channels) encode_channel(s, c);
    });
    group(Op::Statistics, [&] {
      const auto at = detail::begin_record(s, Op::Statistics);
      detail::put_u64(s, stats.message_count);
      detail::put_u16(s, stats.schema_count);
      detail::put_u32(s, stats.channel_count);
      detail::put_u32(s, stats.attachment_count);
      detail::put_u32(s, stats.metadata_count);
      detail::put_u32(s, stats.chunk_count);
      detail::put_u64(s, stats.message_start_time);
      detail::put_u64(s, stats.message_end_time);
      detail::put_u32(s, static_cast<std::uint32_t>(stats.channel_message_counts.size() * 10));
      for (const auto& [id, n] : stats.channel_message_counts) {
        detail::put_u16(s, id);
        detail::put_u64(s, n);
      }
      detail::end_record(s, at);
    });
    group(Op::ChunkIndex, [&] {
      for (const auto& ci : chunk_indexes) {
        const auto at = detail::begin_record(s, Op::ChunkIndex);
        detail::put_u64(s, ci.message_start_time);
        detail::put_u64(s, ci.message_end_time);
        detail::put_u64(s, ci.chunk_start_offset);
        detail::put_u64(s, ci.chunk_length);
        detail::put_u32(s, static_cast<std::uint32_t>(ci.message_index_offsets.size() * 10));
        for (const auto& [id, o] : ci.message_index_offsets) {
          detail::put_u16(s, id);
          detail::put_u64(s, o);
        }
        detail::put_u64(s, ci.message_index_length);
        detail::put_string(s, ci.compression);
        detail::put_u64(s, ci.compressed_size);
        detail::put_u64(s, ci.uncompressed_size);
        detail::end_record(s, at);
      }
    });
    group(Op::MetadataIndex, [&] {
      for (const auto& mi : metadata_indexes) {
        const auto at = detail::begin_record(s, Op::MetadataIndex);
        detail::put_u64(s, mi.offset);
        detail::put_u64(s, mi.length);
        detail::put_string(s, mi.name);
        detail::end_record(s, at);
      }
    });
    const std::uint64_t summary_offset_start = summary_start + s.size();
    for (const auto& g : groups) {
      const auto at = detail::begin_record(s, Op::SummaryOffset);
      detail::put_u8(s, static_cast<std::uint8_t>(g.op));
      detail::put_u64(s, g.start);
      detail::put_u64(s, g.length);
      detail::end_record(s, at);
    }
    // Footer: the CRC covers the summary, the summary offsets and the footer up to and
    // including summary_offset_start.
    const bool has_summary = summary_offset_start > summary_start;
    detail::put_u8(s, static_cast<std::uint8_t>(Op::Footer));
    detail::put_u64(s, 20);
    detail::put_u64(s, has_summary ? summary_start : 0);
    detail::put_u64(s, groups.empty() ? 0 : summary_offset_start);
    detail::put_u32(s, crc32(s.data(), s.size()));
    detail::put_raw(s, kMagic, sizeof kMagic);
    write_all(s);

    const int fd_was = fd;
    fd = -1;
    if (::close(fd_was) != 0) io_error("close failed");
  }
};

McapWriter::McapWriter() : impl_(std::make_unique<Impl>()) {}

McapWriter::McapWriter(const std::filesystem::path& path, WriterOptions options) : McapWriter() {
  open(path, std::move(options));
}

McapWriter::McapWriter(McapWriter&&) noexcept = default;
McapWriter& McapWriter::operator=(McapWriter&& other) noexcept {
  if (this != &other) {
    if (impl_ && impl_->fd >= 0) {
      try {
        close();
      } catch (const Error&) {
      }
    }
    impl_ = std::move(other.impl_);
  }
  return *this;
}

McapWriter::~McapWriter() {
  if (impl_ && impl_->fd >= 0) {
    try {
      close();
    } catch (const Error&) {
      if (impl_->fd >= 0) ::close(impl_->fd);
    }
  }
}

void McapWriter::open(const std::filesystem::path& path, WriterOptions options) {
  if (!impl_) impl_ = std::make_unique<Impl>();
  if (impl_->fd >= 0) close();
  if (options.chunk_size == 0) options.chunk_size = 1;
  *impl_ = Impl{};
  auto& d = *impl_;
  d.path = path;
  d.options = std::move(options);
  d.compressor = std::make_unique<detail::Compressor>(d.options.compression, d.options.zstd_level);
  d.fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (d.fd < 0) d.io_error("cannot create");
  d.chunk.reserve(d.options.chunk_size + 4096);

  Buffer b;
  detail::put_raw(b, kMagic, sizeof kMagic);
  const auto at = detail::begin_record(b, Op::Header);
  detail::put_string(b, d.options.profile);
  detail::put_string(b, d.options.library.empty() ? std::string("marc ") + MARC_RECORD_VERSION + " (marc::record)"
                                                  : d.options.library);
  detail::end_record(b, at);
  d.write_all(b);
}

bool McapWriter::is_open() const { return impl_ && impl_->fd >= 0; }
const std::filesystem::path& McapWriter::path() const { return impl_->path; }

std::uint16_t McapWriter::add_schema(const Schema& schema) {
  auto& d = *impl_;
  d.require_open();
  Schema s = schema;
  if (s.id == 0) {
    std::uint16_t max = 0;
    for (const auto& x : d.schemas) max = std::max(max, x.id);
    if (max == std::numeric_limits<std::uint16_t>::max()) {
      throw Error(d.path.string() + ": too many schemas");
    }
    s.id = static_cast<std::uint16_t>(max + 1);
  }
  for (const auto& x : d.schemas) {
    if (x.id == s.id) {
      if (x.name == s.name && x.encoding == s.encoding && x.data == s.data) return s.id;
      throw Error(d.path.string() + ": schema id " + std::to_string(s.id) + " already used by " + x.name);
    }
  }
  Buffer b;
  d.encode_schema(b, s);
  d.write_all(b);
  d.schemas.push_back(std::move(s));
  ++d.stats.schema_count;
  return d.schemas.back().id;
}

std::uint16_t McapWriter::add_schema(std::string name, std::string encoding, std::string data, std::uint16_t id) {
  return add_schema(Schema{id, std::move(name), std::move(encoding), std::move(data)});
}

std::uint16_t McapWriter::add_channel(const Channel& channel) {
  auto& d = *impl_;
  d.require_open();
  Channel c = channel;
  if (c.schema_id != 0 &&
      std::none_of(d.schemas.begin(), d.schemas.end(), [&](const Schema& s) { return s.id == c.schema_id; })) {
    throw Error(d.path.string() + ": channel " + c.topic + " refers to unknown schema id " +
                std::to_string(c.schema_id));
  }
  if (c.id == 0) {
    std::uint16_t max = 0;
    for (const auto& x : d.channels) max = std::max(max, x.id);
    if (max == std::numeric_limits<std::uint16_t>::max()) {
      throw Error(d.path.string() + ": too many channels");
    }
    c.id = static_cast<std::uint16_t>(max + 1);
  }
  if (c.id < d.channel_slot.size() && d.channel_slot[c.id] >= 0) {
    throw Error(d.path.string() + ": channel id " + std::to_string(c.id) + " already used by " +
                d.channels[static_cast<std::size_t>(d.channel_slot[c.id])].topic);
  }
  Buffer b;
  d.encode_channel(b, c);
  d.write_all(b);
  if (d.channel_slot.size() <= c.id) d.channel_slot.resize(std::size_t{c.id} + 1, -1);
  d.channel_slot[c.id] = static_cast<std::int32_t>(d.channels.size());
  d.channels.push_back(std::move(c));
  d.index.emplace_back();
  ++d.stats.channel_count;
  return d.channels.back().id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                                      StringMap metadata, std::uint16_t id) {
  return add_channel(Channel{id, schema_id, std::move(topic), std::move(message_encoding), std::move(metadata)});
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, const void* data, std::size_t size) {
  auto& d = *impl_;
  d.require_open();
  if (channel_id >= d.channel_slot.size() || d.channel_slot[channel_id] < 0) {
    throw Error(d.path.string() + ": message on unknown channel id " + std::to_string(channel_id));
  }
  const auto slot = static_cast<std::uint16_t>(d.channel_slot[channel_id]);
  auto& entries = d.index[slot];
  if (entries.empty()) d.chunk_channels.push_back(slot);
  entries.emplace_back(log_time, d.chunk.size());

  // Message record: opcode, length, channel_id, sequence, log_time, publish_time, data.
  unsigned char head[1 + 8 + 2 + 4 + 8 + 8];
  head[0] = static_cast<unsigned char>(Op::Message);
  const std::uint64_t len = 2 + 4 + 8 + 8 + size;
  for (std::size_t i = 0; i < 8; ++i) head[1 + i] = static_cast<unsigned char>(len >> (8 * i));
  for (std::size_t i = 0; i < 2; ++i) head[9 + i] = static_cast<unsigned char>(channel_id >> (8 * i));
  for (std::size_t i = 0; i < 4; ++i) head[11 + i] = static_cast<unsigned char>(sequence >> (8 * i));
  for (std::size_t i = 0; i < 8; ++i) head[15 + i] = static_cast<unsigned char>(log_time >> (8 * i));
  for (std::size_t i = 0; i < 8; ++i) {
    head[23 + i] = static_cast<unsigned char>(publish_time >> (8 * i));
  }
  detail::put_raw(d.chunk, head, sizeof head);
  detail::put_raw(d.chunk, data, size);

  if (d.chunk_messages == 0) {
    d.chunk_start = d.chunk_end = log_time;
  } else {
    d.chunk_start = std::min(d.chunk_start, log_time);
    d.chunk_end = std::max(d.chunk_end, log_time);
  }
  ++d.chunk_messages;
  auto& st = d.stats;
  if (st.message_count == 0) {
    st.message_start_time = st.message_end_time = log_time;
  } else {
    st.message_start_time = std::min(st.message_start_time, log_time);
    st.message_end_time = std::max(st.message_end_time, log_time);
  }
  ++st.message_count;
  ++st.channel_message_counts[channel_id];
  if (d.chunk.size() >= d.options.chunk_size) d.flush_chunk();
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, std::span<const std::byte> data) {
  write(channel_id, sequence, log_time, publish_time, data.data(), data.size());
}

void McapWriter::write_metadata(const Metadata& metadata) {
  auto& d = *impl_;
  d.require_open();
  Buffer b;
  const auto at = detail::begin_record(b, Op::Metadata);
  detail::put_string(b, metadata.name);
  detail::put_string_map(b, metadata.entries);
  detail::end_record(b, at);
  d.metadata_indexes.push_back({d.offset, b.size(), metadata.name});
  d.write_all(b);
  ++d.stats.metadata_count;
}

void McapWriter::flush_chunk() {
  impl_->require_open();
  impl_->flush_chunk();
}

void McapWriter::close() {
  if (!is_open()) return;
  impl_->write_summary_and_close();
}

std::uint64_t McapWriter::size_estimate() const { return impl_->offset + impl_->chunk.size(); }
std::uint64_t McapWriter::bytes_written() const { return impl_->offset; }
std::uint64_t McapWriter::messages_flushed() const { return impl_->messages_flushed; }
const Statistics& McapWriter::statistics() const { return impl_->stats; }
const std::vector<Schema>& McapWriter::schemas() const { return impl_->schemas; }
const std::vector<Channel>& McapWriter::channels() const { return impl_->channels; }

// ---- SplittingWriter ---------------------------------------------------------------------

SplittingWriter::SplittingWriter(std::filesystem::path base, SplitOptions split, WriterOptions options)
    : base_(std::move(base)), split_(split), options_(std::move(options)) {
  files_.push_back(part_path(base_, 1));
  writer_.open(files_.back(), options_);
}

SplittingWriter::~SplittingWriter() {
  try {
    close();
  } catch (const Error&) {
  }
}

std::filesystem::path SplittingWriter::part_path(const std::filesystem::path& base, unsigned index) {
  char num[16];
  std::snprintf(num, sizeof num, "_%04u", index);
  std::filesystem::path p = base;
  const std::string ext = base.has_extension() ? base.extension().string() : ".mcap";
  p.replace_filename(base.stem().string() + num + ext);
  return p;
}

std::uint16_t SplittingWriter::add_schema(std::string name, std::string encoding, std::string data, std::uint16_t id) {
  return writer_.add_schema(std::move(name), std::move(encoding), std::move(data), id);
}

std::uint16_t SplittingWriter::add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                                           StringMap metadata, std::uint16_t id) {
  return writer_.add_channel(schema_id, std::move(topic), std::move(message_encoding), std::move(metadata), id);
}

void SplittingWriter::roll() {
  const std::vector<Schema> schemas = writer_.schemas();
  const std::vector<Channel> channels = writer_.channels();
  if (on_close_) on_close_(writer_);
  writer_.close();
  files_.push_back(part_path(base_, static_cast<unsigned>(files_.size() + 1)));
  writer_.open(files_.back(), options_);
  for (const auto& s : schemas) writer_.add_schema(s);
  for (const auto& c : channels) writer_.add_channel(c);
  has_message_ = false;
}

void SplittingWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                            std::uint64_t publish_time, std::span<const std::byte> data) {
  if (has_message_) {
    const bool full = split_.max_bytes != 0 && writer_.bytes_written() >= split_.max_bytes;
    const bool long_enough = split_.max_duration_ns != 0 && log_time >= first_log_time_ &&
                             log_time - first_log_time_ >= split_.max_duration_ns;
    if (full || long_enough) roll();
  }
  if (!has_message_) {
    has_message_ = true;
    first_log_time_ = log_time;
  }
  writer_.write(channel_id, sequence, log_time, publish_time, data);
}

void SplittingWriter::write_metadata(const Metadata& metadata) { writer_.write_metadata(metadata); }

void SplittingWriter::on_close(std::function<void(McapWriter&)> callback) { on_close_ = std::move(callback); }

void SplittingWriter::close() {
  if (closed_) return;
  closed_ = true;
  if (on_close_ && writer_.is_open()) on_close_(writer_);
  writer_.close();
}

McapWriter& SplittingWriter::current() { return writer_; }
const std::vector<std::filesystem::path>& SplittingWriter::files() const { return files_; }

}  // namespace marc::record
