// McapReader: reads an MCAP file (memory-mapped).
//
// A complete file (Footer + trailing Magic, summary CRC valid) is read through its summary:
// schemas, channels, statistics, chunk and metadata indexes, no chunk is touched until the
// messages are iterated. Otherwise (no summary, or a file cut short, e.g. the recorder was
// killed) the data section is scanned record by record: every complete record and chunk is
// recovered, truncated() is true and truncation() says where and why the scan stopped.
//
// Damaged chunks (CRC mismatch, undecodable compressed data) are skipped with an entry in
// problems() naming the chunk's offset; the other chunks stay readable.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "marc/record/types.hpp"

namespace marc::record {

/// Where and why a scan of a file without a (valid) summary stopped.
struct Truncation {
  std::uint64_t offset = 0;  ///< first byte not recovered
  std::string reason;        ///< e.g. "cut inside a chunk at byte 123456"
};

/// What is known of one chunk (from the ChunkIndex, or from the Chunk record when scanning).
struct ChunkInfo {
  ChunkIndex index;
  std::uint32_t uncompressed_crc = 0;
  std::uint64_t records_offset = 0;  ///< file offset of the (compressed) records
};

enum class ReadOrder : std::uint8_t {
  LogTime,  ///< by log_time (stable: equal times keep file order)
  File,     ///< as stored
};

struct ReadOptions {
  bool check_crc = true;  ///< verify chunk CRCs when decompressing
};

class McapReader {
 public:
  /// Opens and indexes `path`. Throws Error for I/O errors, "FILE is not an MCAP file (bad
  /// magic)" and a file cut inside its leading magic; any later cut is a truncation.
  explicit McapReader(const std::filesystem::path& path, ReadOptions options = {});
  ~McapReader();
  McapReader(McapReader&&) noexcept;
  McapReader& operator=(McapReader&&) noexcept;

  [[nodiscard]] const std::filesystem::path& path() const;
  [[nodiscard]] std::uint64_t file_size() const;
  [[nodiscard]] const Header& header() const;
  [[nodiscard]] const std::map<std::uint16_t, Schema>& schemas() const;
  [[nodiscard]] const std::map<std::uint16_t, Channel>& channels() const;
  [[nodiscard]] const std::vector<Metadata>& metadata() const;
  [[nodiscard]] const std::vector<ChunkInfo>& chunks() const;
  /// The summary's Statistics record, or (scan) counts of the recovered records.
  [[nodiscard]] const Statistics& statistics() const;
  /// True if the file has a summary section that was used.
  [[nodiscard]] bool has_summary() const;
  [[nodiscard]] bool truncated() const;
  [[nodiscard]] const std::optional<Truncation>& truncation() const;
  /// Damaged chunks or records met so far (scan, iteration, verify()), one line each.
  [[nodiscard]] const std::vector<std::string>& problems() const;

  /// Calls `fn` for each message (return false to stop). Damaged chunks are skipped (see
  /// problems()). Returns the number of messages delivered.
  std::uint64_t for_each_message(const std::function<bool(const MessageView&)>& fn,
                                 ReadOrder order = ReadOrder::LogTime);
  /// Decompresses every chunk and checks its CRC; returns the new problems.
  std::vector<std::string> verify();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::record
