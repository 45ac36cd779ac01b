// Chunk compression: zstd (one frame, content size recorded) and LZ4 in its frame format
// (what the MCAP registry means by "lz4"; not the raw block format).
#include <lz4frame.h>
#include <zstd.h>

#include <memory>

#include "detail.hpp"

namespace marc::record {

std::string_view compression_name(Compression c) {
  switch (c) {
    case Compression::Zstd:
      return "zstd";
    case Compression::Lz4:
      return "lz4";
    case Compression::None:
      break;
  }
  return "";
}

std::optional<Compression> parse_compression(std::string_view name) {
  if (name.empty() || name == "none") return Compression::None;
  if (name == "zstd") return Compression::Zstd;
  if (name == "lz4") return Compression::Lz4;
  return std::nullopt;
}

namespace detail {

Compressor::Compressor(Compression c, int zstd_level) : c_(c), level_(zstd_level) {
  if (c_ == Compression::Zstd) {
    auto* ctx = ZSTD_createCCtx();
    if (ctx == nullptr) throw Error("zstd: cannot create a compression context");
    ZSTD_CCtx_setParameter(ctx, ZSTD_c_compressionLevel, level_);
    zstd_ = ctx;
  }
}

Compressor::~Compressor() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(zstd_)); }

bool Compressor::compress(std::span<const unsigned char> in, Buffer& out, std::string& error) {
  const std::size_t at = out.size();
  switch (c_) {
    case Compression::None:
      put_raw(out, in.data(), in.size());
      return true;
    case Compression::Zstd: {
      out.resize(at + ZSTD_compressBound(in.size()));
      auto* ctx = static_cast<ZSTD_CCtx*>(zstd_);
      const std::size_t n = ZSTD_compress2(ctx, out.data() + at, out.size() - at, in.data(), in.size());
      if (ZSTD_isError(n) != 0U) {
        out.resize(at);
        error = std::string("zstd: ") + ZSTD_getErrorName(n);
        return false;
      }
      out.resize(at + n);
      return true;
    }
    case Compression::Lz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();
      prefs.frameInfo.blockSizeID = LZ4F_max4MB;
      out.resize(at + LZ4F_compressFrameBound(in.size(), &prefs));
      const std::size_t n = LZ4F_compressFrame(out.data() + at, out.size() - at, in.data(), in.size(), &prefs);
      if (LZ4F_isError(n) != 0U) {
        out.resize(at);
        error = std::string("lz4: ") + LZ4F_getErrorName(n);
        return false;
      }
      out.resize(at + n);
      return true;
    }
  }
  return false;
}

std::string decompress(std::string_view name, std::span<const unsigned char> in, std::span<unsigned char> out) {
  if (name.empty()) {
    if (in.size() != out.size()) {
      return "uncompressed chunk holds " + std::to_string(in.size()) + " bytes, header says " +
             std::to_string(out.size());
    }
    if (!in.empty()) std::memcpy(out.data(), in.data(), in.size());
    return {};
  }
  if (name == "zstd") {
    const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
    if (ZSTD_isError(n) != 0U) return std::string("zstd: ") + ZSTD_getErrorName(n);
    if (n != out.size()) {
      return "zstd data decompresses to " + std::to_string(n) + " bytes, header says " + std::to_string(out.size());
    }
    return {};
  }
  if (name == "lz4") {
    LZ4F_dctx* raw = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION)) != 0U) {
      return "lz4: cannot create a decompression context";
    }
    const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> dctx(raw,
                                                                                    &LZ4F_freeDecompressionContext);
    std::size_t src_at = 0, dst_at = 0;
    for (;;) {
      std::size_t src_n = in.size() - src_at;
      std::size_t dst_n = out.size() - dst_at;
      const std::size_t hint =
          LZ4F_decompress(dctx.get(), out.data() + dst_at, &dst_n, in.data() + src_at, &src_n, nullptr);
      if (LZ4F_isError(hint) != 0U) return std::string("lz4: ") + LZ4F_getErrorName(hint);
      src_at += src_n;
      dst_at += dst_n;
      if (hint == 0) {
        if (src_at == in.size()) break;  // frame done; concatenated frames continue below
        continue;
      }
      if (src_n == 0 && dst_n == 0) {
        return src_at == in.size() ? "lz4: frame cut short" : "lz4: data decompresses to more than the header says";
      }
    }
    if (dst_at != out.size()) {
      return "lz4 data decompresses to " + std::to_string(dst_at) + " bytes, header says " + std::to_string(out.size());
    }
    return {};
  }
  return "unsupported compression \"" + std::string(name) + "\"";
}

}  // namespace detail
}  // namespace marc::record
