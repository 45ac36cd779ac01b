// info(path): what `marc bag info` prints — duration, per-topic counts, types and rates,
// compression, chunks, metadata (lost-sample counts) and whether the file was cut short.
// Uses the summary when present (no chunk is decompressed); a truncated file is scanned.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "marc/record/types.hpp"

namespace marc::record {

struct TopicInfo {
  std::uint16_t channel_id = 0;
  std::string topic;
  std::string type;  ///< schema name ("" without schema)
  std::string message_encoding;
  std::uint64_t message_count = 0;
  double rate_hz = 0.0;  ///< message_count / bag duration (0 for a zero duration)
  StringMap metadata;    ///< the channel's metadata (QoS, ...)
};

struct BagInfo {
  std::filesystem::path path;
  std::uint64_t file_size = 0;
  std::string profile, library;
  std::uint64_t message_count = 0;
  std::uint64_t start_time = 0, end_time = 0;  ///< log time [ns]
  double duration_s = 0.0;
  std::vector<TopicInfo> topics;  ///< sorted by topic name
  std::uint32_t chunk_count = 0;
  std::map<std::string, std::uint32_t> chunks_by_compression;  ///< "" : uncompressed
  std::uint64_t compressed_bytes = 0, uncompressed_bytes = 0;  ///< chunk records
  double compression_ratio = 1.0;                              ///< uncompressed / compressed
  std::vector<Metadata> metadata;
  bool has_summary = false;
  bool truncated = false;
  std::string truncation;             ///< where and why (when truncated)
  std::vector<std::string> problems;  ///< damaged chunks met while reading
};

/// Throws Error (not an MCAP file, I/O).
[[nodiscard]] BagInfo info(const std::filesystem::path& path);
/// The text `marc bag info` prints (multi-line, ends with a newline).
[[nodiscard]] std::string render_info(const BagInfo& info);
/// "2024-05-01 12:00:03.123456789 UTC" for ns since the Unix epoch; "12.500000000 s" for
/// times before 2000 (a clock that is not the wall clock, e.g. simulation time).
[[nodiscard]] std::string format_time(std::uint64_t ns);

}  // namespace marc::record
