// Internal: little-endian record encoding/decoding and chunk (de)compression.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "marc/record/types.hpp"

namespace marc::record::detail {

using Buffer = std::vector<unsigned char>;

// ---- encoding (appending to a Buffer) ---------------------------------------------------
inline void put_raw(Buffer& b, const void* p, std::size_t n) {
  if (n == 0) return;
  const std::size_t at = b.size();
  b.resize(at + n);
  std::memcpy(b.data() + at, p, n);
}
template <typename T>
inline void put_le(Buffer& b, T v) {
  unsigned char tmp[sizeof(T)];
  for (std::size_t i = 0; i < sizeof(T); ++i) tmp[i] = static_cast<unsigned char>(v >> (8 * i));
  put_raw(b, tmp, sizeof(T));
}
inline void put_u8(Buffer& b, std::uint8_t v) { b.push_back(v); }
inline void put_u16(Buffer& b, std::uint16_t v) { put_le(b, v); }
inline void put_u32(Buffer& b, std::uint32_t v) { put_le(b, v); }
inline void put_u64(Buffer& b, std::uint64_t v) { put_le(b, v); }
inline void put_string(Buffer& b, std::string_view s) {
  put_u32(b, static_cast<std::uint32_t>(s.size()));
  put_raw(b, s.data(), s.size());
}
inline void put_string_map(Buffer& b, const StringMap& m) {
  std::uint32_t len = 0;
  for (const auto& [k, v] : m) len += static_cast<std::uint32_t>(8 + k.size() + v.size());
  put_u32(b, len);
  for (const auto& [k, v] : m) {
    put_string(b, k);
    put_string(b, v);
  }
}
/// Opcode + a placeholder length; returns the position to pass to end_record().
inline std::size_t begin_record(Buffer& b, Op op) {
  put_u8(b, static_cast<std::uint8_t>(op));
  const std::size_t at = b.size();
  put_u64(b, 0);
  return at;
}
inline void end_record(Buffer& b, std::size_t at) {
  const std::uint64_t len = b.size() - at - 8;
  for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<unsigned char>(len >> (8 * i));
}

// ---- decoding ---------------------------------------------------------------------------
template <typename T>
inline T get_le(const unsigned char* p) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(static_cast<T>(p[i]) << (8 * i));
  return v;
}

/// Bounds-checked cursor over one record's content: every read past the end sets !ok() and
/// returns zero / empty, so a malformed record is detected once, after parsing.
class Cursor {
 public:
  Cursor(const unsigned char* p, std::size_t n) : p_(p), end_(p + n) {}
  [[nodiscard]] bool ok() const { return ok_; }
  [[nodiscard]] std::size_t left() const { return static_cast<std::size_t>(end_ - p_); }
  [[nodiscard]] const unsigned char* pos() const { return p_; }
  template <typename T>
  T get() {
    if (!take(sizeof(T))) return T{};
    return get_le<T>(p_ - sizeof(T));
  }
  std::uint8_t u8() { return get<std::uint8_t>(); }
  std::uint16_t u16() { return get<std::uint16_t>(); }
  std::uint32_t u32() { return get<std::uint32_t>(); }
  std::uint64_t u64() { return get<std::uint64_t>(); }
  std::span<const unsigned char> bytes(std::uint64_t n) {
    if (!take(n)) return {};
    return {p_ - n, static_cast<std::size_t>(n)};
  }
  std::string string() {
    const std::uint32_t n = u32();
    const auto b = bytes(n);
    return {reinterpret_cast<const char*>(b.data()), b.size()};
  }
  StringMap string_map() {
    StringMap m;
    const std::uint32_t n = u32();
    auto inner = bytes(n);
    Cursor c(inner.data(), inner.size());
    while (ok_ && c.ok() && c.left() > 0) {
      std::string k = c.string();
      std::string v = c.string();
      if (c.ok()) m.emplace(std::move(k), std::move(v));
    }
    if (!c.ok()) ok_ = false;
    return m;
  }
  template <typename V>
  std::map<std::uint16_t, V> u16_map() {
    std::map<std::uint16_t, V> m;
    const std::uint32_t n = u32();
    auto inner = bytes(n);
    Cursor c(inner.data(), inner.size());
    while (ok_ && c.ok() && c.left() > 0) {
      const auto k = c.u16();
      const auto v = c.get<V>();
      if (c.ok()) m[k] = v;
    }
    if (!c.ok()) ok_ = false;
    return m;
  }

 private:
  bool take(std::uint64_t n) {
    if (!ok_ || n > left()) {
      ok_ = false;
      p_ = end_;
      return false;
    }
    p_ += n;
    return true;
  }
  const unsigned char* p_;
  const unsigned char* end_;
  bool ok_ = true;
};

// ---- compression ------------------------------------------------------------------------
/// Reusable compression state (a zstd context, LZ4 preferences).
class Compressor {
 public:
  Compressor(Compression c, int zstd_level);
  ~Compressor();
  Compressor(const Compressor&) = delete;
  Compressor& operator=(const Compressor&) = delete;
  /// Appends the compressed form of `in` to `out`; returns false with `error` set on failure.
  bool compress(std::span<const unsigned char> in, Buffer& out, std::string& error);

 private:
  Compression c_;
  int level_;
  void* zstd_ = nullptr;  // ZSTD_CCtx*
};

/// Decompresses `in` (compression `name`: "", "zstd", "lz4") into exactly `out.size()` bytes.
/// Returns "" or a description of the failure.
std::string decompress(std::string_view name, std::span<const unsigned char> in, std::span<unsigned char> out);

}  // namespace marc::record::detail
