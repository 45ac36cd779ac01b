// McapWriter: one MCAP file, written front to back without seeking.
//
//   Magic, Header, then the data section: Schema / Channel / Metadata records are written
//   directly (outside chunks) when they are added, so every chunk that uses them comes after
//   them and a truncated file still decodes; Message records are buffered into a Chunk
//   (compressed zstd / lz4 frame / none, CRC32 of the uncompressed records) that is written
//   to the OS with write(2) as soon as it is full, followed by one MessageIndex per channel.
//   close() writes the last chunk, DataEnd, the summary (Schema, Channel, Statistics,
//   ChunkIndex, MetadataIndex groups), SummaryOffset records, Footer and the closing Magic.
//
// A process killed at any moment leaves a file whose finished chunks are all readable
// (McapReader's scan recovers them). The per-message path throws only on I/O errors.
// Not thread-safe: one writer per thread (the recorder serialises into it).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "marc/record/types.hpp"

namespace marc::record {

struct WriterOptions {
  Compression compression = Compression::Zstd;
  /// A chunk is closed and written once its uncompressed records reach this size.
  std::size_t chunk_size = 1024 * 1024;
  int zstd_level = 3;   ///< 1 (fastest) .. 19; 3 is zstd's default
  std::string profile;  ///< Header.profile ("" : no well-known profile)
  std::string library;  ///< Header.library; "" : "marc <version> (marc::record)"
};

class McapWriter {
 public:
  McapWriter();
  /// Opens (creates or truncates) `path` and writes Magic + Header. Throws Error.
  explicit McapWriter(const std::filesystem::path& path, WriterOptions options = {});
  McapWriter(McapWriter&&) noexcept;
  McapWriter& operator=(McapWriter&&) noexcept;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  /// Closes the file if still open (errors are swallowed here: call close() to see them).
  ~McapWriter();

  void open(const std::filesystem::path& path, WriterOptions options = {});
  [[nodiscard]] bool is_open() const;
  [[nodiscard]] const std::filesystem::path& path() const;

  /// Registers a schema; `id` 0 picks the next free id. Returns the id. Written at once.
  std::uint16_t add_schema(std::string name, std::string encoding, std::string data, std::uint16_t id = 0);
  std::uint16_t add_schema(const Schema& schema);
  /// Registers a channel (schema_id 0: no schema); `id` 0 picks the next free id (ids start
  /// at 1). Returns the id. Throws Error for an unknown schema id or a reused channel id.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                            StringMap metadata = {}, std::uint16_t id = 0);
  std::uint16_t add_channel(const Channel& channel);

  /// Appends one message to the current chunk (writing the chunk out when it is full).
  /// Throws Error only for an unknown channel id (a programming error) or an I/O error.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
             std::span<const std::byte> data);
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
             const void* data, std::size_t size);

  /// A Metadata record (data section, outside chunks; indexed in the summary).
  void write_metadata(const Metadata& metadata);

  /// Writes the current chunk out now (nothing if it is empty).
  void flush_chunk();
  /// Finishes the file (last chunk, DataEnd, summary, footer, magic) and closes it.
  void close();

  /// Bytes written to the file so far plus the uncompressed size of the open chunk.
  [[nodiscard]] std::uint64_t size_estimate() const;
  [[nodiscard]] std::uint64_t bytes_written() const;
  /// Messages in chunks already handed to the OS (what survives a SIGKILL now).
  [[nodiscard]] std::uint64_t messages_flushed() const;
  /// Counts so far (the open chunk's messages included).
  [[nodiscard]] const Statistics& statistics() const;
  [[nodiscard]] const std::vector<Schema>& schemas() const;
  [[nodiscard]] const std::vector<Channel>& channels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct SplitOptions {
  /// 0: no size limit. Compared with bytes_written() (finished chunks), so a part ends at
  /// max_bytes plus at most one compressed chunk and the summary.
  std::uint64_t max_bytes = 0;
  std::uint64_t max_duration_ns = 0;  ///< 0: no limit (log time since the file's first message)
};

/// Writes `name_0001.mcap`, `name_0002.mcap`, ... from a base path `name.mcap` (numbered from
/// the first part on, so the parts sort by name): a new file is started before a message that
/// would go into a file whose finished chunks already reached max_bytes, or whose
/// log time is max_duration_ns or more after that file's first message. Every file starts with
/// all schemas and channels (same ids), so each one is a complete MCAP file on its own.
class SplittingWriter {
 public:
  SplittingWriter(std::filesystem::path base, SplitOptions split, WriterOptions options = {});
  ~SplittingWriter();
  SplittingWriter(const SplittingWriter&) = delete;
  SplittingWriter& operator=(const SplittingWriter&) = delete;

  /// The name of part `index` (1-based): base "out/run.mcap" -> "out/run_0003.mcap".
  [[nodiscard]] static std::filesystem::path part_path(const std::filesystem::path& base, unsigned index);

  std::uint16_t add_schema(std::string name, std::string encoding, std::string data, std::uint16_t id = 0);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string topic, std::string message_encoding,
                            StringMap metadata = {}, std::uint16_t id = 0);
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time, std::uint64_t publish_time,
             std::span<const std::byte> data);
  /// Into the current file.
  void write_metadata(const Metadata& metadata);
  /// Called with the file about to be closed (a roll or close()), e.g. to add Metadata.
  void on_close(std::function<void(McapWriter&)> callback);
  void close();

  [[nodiscard]] McapWriter& current();
  [[nodiscard]] const std::vector<std::filesystem::path>& files() const;

 private:
  void roll();
  std::filesystem::path base_;
  SplitOptions split_;
  WriterOptions options_;
  McapWriter writer_;
  std::vector<std::filesystem::path> files_;
  std::function<void(McapWriter&)> on_close_;
  bool has_message_ = false;
  std::uint64_t first_log_time_ = 0;
  bool closed_ = false;
};

}  // namespace marc::record
