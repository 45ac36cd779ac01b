// Shared helpers of the marc::record tests: a scratch directory, deterministic payloads, and
// a reader-side collection of messages.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "marc/record/reader.hpp"
#include "marc/record/writer.hpp"

namespace marc::record::test {

/// A fresh directory under /tmp, removed when the object goes.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : dir_(std::filesystem::temp_directory_path() / ("marc_record_" + name + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  [[nodiscard]] std::filesystem::path operator/(const std::string& f) const { return dir_ / f; }
  [[nodiscard]] const std::filesystem::path& path() const { return dir_; }

 private:
  std::filesystem::path dir_;
};

/// Payload of message `seq` on `channel`: `size` bytes derived from both (compressible but
/// not constant).
inline std::vector<std::byte> payload(std::uint16_t channel, std::uint32_t seq, std::size_t size) {
  std::vector<std::byte> p(size);
  std::uint32_t x = seq * 2654435761U + channel * 40503U + 1U;
  for (std::size_t i = 0; i < size; ++i) {
    if (i % 8 == 0) x = x * 1664525U + 1013904223U;
    p[i] = static_cast<std::byte>((i % 16 < 8) ? (x >> (i % 8 * 3)) & 0xFFU : i & 0x0FU);
  }
  return p;
}

struct Got {
  std::uint16_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::vector<std::byte> data;
  std::string topic, schema;
};

inline std::vector<Got> read_all(McapReader& r, ReadOrder order = ReadOrder::LogTime) {
  std::vector<Got> out;
  r.for_each_message(
      [&](const MessageView& v) {
        Got g;
        g.channel = v.channel_id;
        g.sequence = v.sequence;
        g.log_time = v.log_time;
        g.publish_time = v.publish_time;
        g.data.assign(v.data.begin(), v.data.end());
        if (v.channel != nullptr) g.topic = v.channel->topic;
        if (v.schema != nullptr) g.schema = v.schema->name;
        out.push_back(std::move(g));
        return true;
      },
      order);
  return out;
}

inline std::vector<unsigned char> file_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline void write_bytes(const std::filesystem::path& p, const unsigned char* data, std::size_t n) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n));
}

}  // namespace marc::record::test
