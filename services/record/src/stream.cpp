#include "marc/record/stream.hpp"

#include <fstream>
#include <iterator>

#include "detail.hpp"

namespace marc::record {

namespace {

using detail::Cursor;

std::string offset_text(std::uint64_t at) { return "at byte " + std::to_string(at); }

Bytes to_bytes(std::span<const unsigned char> b) { return {b.begin(), b.end()}; }

// The fields of one record's content, or false when the record is not one a streamed reader
// passes on (MessageIndex) or its opcode is unknown (skipped, as the specification asks).
bool parse(Op op, Cursor& c, StreamedRecord& r) {
  auto add = [&](const char* n, FieldValue v) {
    r.fields.emplace_back();
    r.fields.back().first = n;
    r.fields.back().second = std::move(v);
  };
  auto u64 = [&](const char* n) { add(n, c.u64()); };
  auto u32 = [&](const char* n) { add(n, std::uint64_t{c.u32()}); };
  auto u16 = [&](const char* n) { add(n, std::uint64_t{c.u16()}); };
  auto str = [&](const char* n) { add(n, c.string()); };
  auto map = [&](const char* n) { add(n, c.string_map()); };
  auto u16map = [&](const char* n) { add(n, c.u16_map<std::uint64_t>()); };
  auto bytes32 = [&](const char* n) { add(n, to_bytes(c.bytes(c.u32()))); };
  auto bytes64 = [&](const char* n) { add(n, to_bytes(c.bytes(c.u64()))); };
  r.op = op;
  switch (op) {
    case Op::Header:
      r.type = "Header";
      str("profile");
      str("library");
      return true;
    case Op::Footer:
      r.type = "Footer";
      u64("summary_start");
      u64("summary_offset_start");
      u32("summary_crc");
      return true;
    case Op::Schema:
      r.type = "Schema";
      u16("id");
      str("name");
      str("encoding");
      bytes32("data");
      return true;
    case Op::Channel:
      r.type = "Channel";
      u16("id");
      u16("schema_id");
      str("topic");
      str("message_encoding");
      map("metadata");
      return true;
    case Op::Message: {
      r.type = "Message";
      u16("channel_id");
      u32("sequence");
      u64("log_time");
      u64("publish_time");
      // The data runs to the end of the record: no padding can follow it.
      add("data", to_bytes(c.bytes(c.left())));
      return true;
    }
    case Op::ChunkIndex:
      r.type = "ChunkIndex";
      u64("message_start_time");
      u64("message_end_time");
      u64("chunk_start_offset");
      u64("chunk_length");
      u16map("message_index_offsets");
      u64("message_index_length");
      str("compression");
      u64("compressed_size");
      u64("uncompressed_size");
      return true;
    case Op::Attachment:
      r.type = "Attachment";
      u64("log_time");
      u64("create_time");
      str("name");
      str("media_type");
      bytes64("data");
      c.u32();  // crc: checked by the caller
      return true;
    case Op::AttachmentIndex:
      r.type = "AttachmentIndex";
      u64("offset");
      u64("length");
      u64("log_time");
      u64("create_time");
      u64("data_size");
      str("name");
      str("media_type");
      return true;
    case Op::Statistics:
      r.type = "Statistics";
      u64("message_count");
      u16("schema_count");
      u32("channel_count");
      u32("attachment_count");
      u32("metadata_count");
      u32("chunk_count");
      u64("message_start_time");
      u64("message_end_time");
      u16map("channel_message_counts");
      return true;
    case Op::Metadata:
      r.type = "Metadata";
      str("name");
      map("metadata");
      return true;
    case Op::MetadataIndex:
      r.type = "MetadataIndex";
      u64("offset");
      u64("length");
      str("name");
      return true;
    case Op::SummaryOffset:
      r.type = "SummaryOffset";
      add("group_opcode", std::uint64_t{c.u8()});
      u64("group_start");
      u64("group_length");
      return true;
    case Op::DataEnd:
      r.type = "DataEnd";
      u32("data_section_crc");
      return true;
    case Op::Chunk:
    case Op::MessageIndex:
      break;
  }
  return false;
}

// The records of `data` (a file's body, or a chunk's decompressed records) from `begin`;
// `base` is the file offset of data[0] for messages; `in_chunk` limits what may appear.
void walk(const unsigned char* data, std::size_t size, std::size_t begin, std::uint64_t base, bool in_chunk,
          const std::function<void(const StreamedRecord&)>& fn) {
  std::size_t at = begin;
  while (at < size) {
    const std::uint64_t where = base + at;
    if (size - at < 9) throw Error(offset_text(where) + ": a record cut short (its opcode and length need 9 bytes)");
    const auto op = static_cast<Op>(data[at]);
    const auto len = detail::get_le<std::uint64_t>(data + at + 1);
    if (len > size - at - 9) {
      throw Error(offset_text(where) + ": a record of " + std::to_string(len) + " bytes runs past the " +
                  (in_chunk ? "chunk's records" : "file's end"));
    }
    const unsigned char* body = data + at + 9;
    at += 9 + static_cast<std::size_t>(len);
    Cursor c(body, static_cast<std::size_t>(len));
    if (op == Op::Chunk && !in_chunk) {
      c.u64();  // message_start_time
      c.u64();  // message_end_time: both are the messages' own, passed on with them
      const std::uint64_t uncompressed = c.u64();
      const std::uint32_t crc = c.u32();
      const std::string compression = c.string();
      const auto compressed = c.bytes(c.u64());
      if (!c.ok()) throw Error(offset_text(where) + ": a chunk record whose fields run past its end");
      if (compression != "" && compression != "zstd" && compression != "lz4") {
        throw Error(offset_text(where) + ": chunk compression '" + compression +
                    "' is not one this reader knows "
                    "(none, zstd, lz4)");
      }
      std::vector<unsigned char> records(static_cast<std::size_t>(uncompressed));
      if (const auto why = detail::decompress(compression, compressed, records); !why.empty()) {
        throw Error(offset_text(where) + ": the chunk's records do not decompress: " + why);
      }
      if (crc != 0 && crc32(records.data(), records.size()) != crc) {
        throw Error(offset_text(where) + ": the chunk's CRC does not match its records");
      }
      walk(records.data(), records.size(), 0, 0, true, fn);
      continue;
    }
    StreamedRecord r;
    if (!parse(op, c, r)) continue;  // MessageIndex, or an opcode from a newer specification
    if (in_chunk && op != Op::Schema && op != Op::Channel && op != Op::Message) {
      throw Error(offset_text(where) + ": a " + r.type + " record inside a chunk (only Schema, Channel, Message)");
    }
    if (!c.ok()) throw Error(offset_text(where) + ": a " + r.type + " record whose fields run past its end");
    if (op == Op::Attachment) {
      const auto stored = detail::get_le<std::uint32_t>(body + len - 4 - c.left());
      if (stored != 0 && crc32(body, static_cast<std::size_t>(len) - 4 - c.left()) != stored) {
        throw Error(offset_text(where) + ": the attachment's CRC does not match its fields");
      }
    }
    fn(r);
  }
}

}  // namespace

void stream_records(const std::filesystem::path& path, const std::function<void(const StreamedRecord&)>& fn) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open");
  const std::vector<unsigned char> file{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (file.size() < 8 || !std::equal(std::begin(kMagic), std::end(kMagic), file.begin())) {
    throw Error(path.string() + " is not an MCAP file (bad magic)");
  }
  // The body: between the leading magic and the trailing one (when the file has it).
  std::size_t end = file.size();
  if (end >= 16 && std::equal(std::begin(kMagic), std::end(kMagic), file.end() - 8)) end -= 8;
  try {
    walk(file.data(), end, 8, 0, false, fn);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
}

}  // namespace marc::record
