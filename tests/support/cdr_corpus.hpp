// A fixed corpus of malformed serialized samples for one IDL type, made from a valid sample of
// it (fill_pattern) and the layout cdr_check reports: the bytes a misbehaving peer can put in
// a DATA submessage. Used by the decoder fuzz tests (both backends, no network) and by
// `marc_bus_peer write-malformed` (over the wire). Deterministic for a given type and seed.
#pragma once

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "marc/types/types.hpp"

namespace marc::test {

enum class Expect {
  kValid,       // the unmodified sample: decodes, validates and equals the original
  kReject,      // every backend must drop it (undecodable) or refuse it (validate)
  kRejectFast,  // the Fast DDS backend must; Cyclone may read it differently (see docs/bus.md)
  kNoCrash,     // random damage: anything but a crash or an exception
};

struct Mutant {
  std::string name;
  std::vector<std::uint8_t> bytes;
  Expect expect;
  // Over the wire, Cyclone DDS drops a sample whose encapsulation identifier it does not know
  // without a log line or a status: no reader of ours can count it (docs/bus.md).
  bool cyclone_drops_silently = false;
};

inline void put_u32(std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
  // Our writer is little endian (CDR_LE): the corpus starts from one of its samples.
  for (int i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}

inline std::uint32_t get_u32(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(b[at + i]) << (8 * i);
  return v;
}

inline std::vector<std::uint8_t> valid_bytes(const types::TypeEntry& e, std::uint64_t seed) {
  void* s = e.create();
  e.fill(s, seed);
  std::vector<std::uint8_t> out;
  e.serialize(s, out);
  e.destroy(s);
  return out;
}

inline std::vector<Mutant> make_corpus(const types::TypeEntry& e, std::uint64_t seed = 1, int random_count = 24) {
  std::vector<Mutant> out;
  const std::vector<std::uint8_t> good = valid_bytes(e, seed);
  out.push_back({"valid", good, Expect::kValid});
  auto with = [&](std::string name, Expect ex, auto&& mutate) {
    std::vector<std::uint8_t> b = good;
    mutate(b);
    out.push_back({std::move(name), std::move(b), ex});
  };
  const auto layout = e.cdr_layout(good.data(), good.size());
  for (const auto& f : layout) {
    switch (f.kind) {
      case types::CdrFieldKind::kBool:
        with(f.path + " bool byte 7", Expect::kReject, [&](auto& b) { b[f.offset] = 7; });
        with(f.path + " bool byte 0xff", Expect::kReject, [&](auto& b) { b[f.offset] = 0xff; });
        break;
      case types::CdrFieldKind::kEnum:
        with(f.path + " enum 1000", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, 1000); });
        with(f.path + " enum 2^32-1", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, 0xffffffffu); });
        break;
      case types::CdrFieldKind::kSequenceLength:
        if (f.bound) {
          with(f.path + " sequence length bound+1", Expect::kReject,
               [&](auto& b) { put_u32(b, f.offset, f.bound + 1); });
        }
        with(f.path + " sequence length 2^32-1", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, 0xffffffffu); });
        with(f.path + " sequence length 2^28", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, 1u << 28); });
        break;
      case types::CdrFieldKind::kStringLength: {
        const std::uint32_t n = get_u32(good, f.offset);
        if (f.bound) {
          with(f.path + " string length bound+2", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, f.bound + 2); });
        }
        with(f.path + " string length 2^32-1", Expect::kReject, [&](auto& b) { put_u32(b, f.offset, 0xffffffffu); });
        if (n >= 1) {
          with(f.path + " string without its NUL", Expect::kReject, [&](auto& b) { b[f.offset + 4 + n - 1] = 'A'; });
        }
        if (n >= 3) {
          // Cyclone keeps the C string, which ends at the first NUL: a shorter valid string.
          with(f.path + " string with a NUL inside", Expect::kRejectFast, [&](auto& b) { b[f.offset + 4] = 0; });
        }
        break;
      }
      case types::CdrFieldKind::kScalar:
        break;
    }
  }
  for (std::size_t cut : {std::size_t{0}, std::size_t{2}, std::size_t{4}, good.size() / 2, good.size() - 1}) {
    if (cut >= good.size()) continue;
    out.push_back({"truncated to " + std::to_string(cut) + " bytes",
                   std::vector<std::uint8_t>(good.begin(), good.begin() + static_cast<long>(cut)), Expect::kReject});
  }
  with("64 bytes past the end", Expect::kRejectFast, [&](auto& b) { b.insert(b.end(), 64, std::uint8_t{0x5a}); });
  with("encapsulation PL_CDR_LE", Expect::kRejectFast, [&](auto& b) { b[1] = 0x03; });
  with("encapsulation XCDR2 (D_CDR2_LE)", Expect::kRejectFast, [&](auto& b) { b[1] = 0x09; });
  with("encapsulation 0xffff", Expect::kReject, [&](auto& b) { b[0] = b[1] = 0xff; });
  out.back().cyclone_drops_silently = true;

  std::mt19937_64 rng(seed * 0x9e3779b97f4a7c15ULL + good.size());
  for (int i = 0; i < random_count; ++i) {
    // Damage at random places of the valid sample: one to four bytes.
    std::vector<std::uint8_t> b = good;
    const int hits = 1 + static_cast<int>(rng() % 4);
    for (int h = 0; h < hits; ++h) b[4 + rng() % (b.size() - 4)] = static_cast<std::uint8_t>(rng());
    out.push_back({"random damage " + std::to_string(i), std::move(b), Expect::kNoCrash});
  }
  for (int i = 0; i < random_count; ++i) {
    // Random bytes behind a plain CDR_LE header, of random length.
    std::vector<std::uint8_t> b(4 + rng() % (2 * good.size() + 16));
    for (std::size_t k = 4; k < b.size(); ++k) b[k] = static_cast<std::uint8_t>(rng());
    b[0] = 0x00;
    b[1] = 0x01;
    out.push_back({"random bytes " + std::to_string(i), std::move(b), Expect::kNoCrash});
  }
  return out;
}

}  // namespace marc::test
