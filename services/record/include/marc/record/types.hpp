// The MCAP records marc writes and reads (https://mcap.dev/spec, major version 0), as plain
// values. All times are nanoseconds (log_time: when the recorder received the sample,
// publish_time: the sample's source timestamp). docs/recording.md says what marc puts where.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace marc::record {

/// Every error of this library: I/O (the message names the file and the OS error) and
/// malformed files (the message names the file and the byte offset).
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using StringMap = std::map<std::string, std::string>;

enum class Compression : std::uint8_t { None, Zstd, Lz4 };

/// "" / "zstd" / "lz4": the Chunk record's `compression` string.
[[nodiscard]] std::string_view compression_name(Compression c);
/// Accepts "", "none", "zstd", "lz4"; nullopt otherwise.
[[nodiscard]] std::optional<Compression> parse_compression(std::string_view name);

struct Header {
  std::string profile;
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;
  std::string name;      ///< fully qualified type name, e.g. "marc::types::Estimate"
  std::string encoding;  ///< "omgidl" for marc
  std::string data;      ///< the IDL text
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;
  std::string topic;
  std::string message_encoding;  ///< "cdr" for marc
  StringMap metadata;            ///< e.g. "type", "qos.*" (docs/recording.md)
};

/// A message as read: `data` points into the reader's buffers (valid during the callback).
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  std::span<const std::byte> data;
  const Channel* channel = nullptr;  ///< nullptr when the file never defined the channel
  const Schema* schema = nullptr;    ///< nullptr for schema id 0 or an undefined schema
};

struct Metadata {
  std::string name;
  StringMap entries;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;  ///< file offset of the Chunk record (its opcode)
  std::uint64_t chunk_length = 0;        ///< whole record, opcode and length included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string name;
};

/// MCAP record opcodes.
enum class Op : std::uint8_t {
  Header = 0x01,
  Footer = 0x02,
  Schema = 0x03,
  Channel = 0x04,
  Message = 0x05,
  Chunk = 0x06,
  MessageIndex = 0x07,
  ChunkIndex = 0x08,
  Attachment = 0x09,
  AttachmentIndex = 0x0A,
  Statistics = 0x0B,
  Metadata = 0x0C,
  MetadataIndex = 0x0D,
  SummaryOffset = 0x0E,
  DataEnd = 0x0F,
};

/// 0x89 'M' 'C' 'A' 'P' '0' '\r' '\n'
inline constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

/// CRC-32 (IEEE 802.3, reflected, as zlib): crc32(data) or crc32(more, previous).
[[nodiscard]] std::uint32_t crc32(std::span<const std::byte> data, std::uint32_t previous = 0);
[[nodiscard]] std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t previous = 0);

}  // namespace marc::record
