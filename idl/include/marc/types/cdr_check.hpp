// A structural check of one serialized sample (XCDR1 plain CDR, the 4-byte encapsulation header
// first) against its IDL type, before any deserialiser sees it. The bus runs it on every sample
// the Fast DDS backend decodes and `marc play` on every message it plays: fastcdr trusts its
// input (a bool byte other than 0/1 throws from inside the vendor's reader; a sequence length of
// 2^32-1 is a resize() of that many elements), so what it may not meet is refused here, with the
// field named:
//   - an encapsulation other than CDR_BE / CDR_LE (0x0000 / 0x0001);
//   - a payload that ends inside a field (truncated), or that goes on for 8 bytes or more
//     after the sample's last field (oversized; less is alignment padding);
//   - a bool byte other than 0 or 1;
//   - a string whose length word is past its bound (+1 for the NUL) or past the payload, that
//     is not NUL-terminated, or that holds a NUL inside;
//   - a sequence whose length word is past its bound or past the payload.
// Values (NaN, @range, enum values) are validate()'s business, after decoding.
//
// cdr_layout() lists where each checked scalar, string and sequence length sits: the fuzz
// corpus of the tests mutates exactly those bytes.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "marc/types/reflect_base.hpp"
#include "marc/types/reflect_gen.hpp"

namespace marc::types {

enum class CdrFieldKind { kBool, kEnum, kScalar, kStringLength, kSequenceLength };

struct CdrField {
  std::string path;  // "stamp.step", "networks[2].weights"
  CdrFieldKind kind;
  std::size_t offset;       // from the first byte of the payload (the encapsulation header)
  std::size_t size;         // bytes of the scalar or length word
  std::uint32_t bound = 0;  // strings and sequences: the IDL bound (0: unbounded)
};

namespace cdr_detail {

class Walker {
 public:
  Walker(const std::uint8_t* data, std::size_t size, std::vector<CdrField>* layout)
      : data_(data), size_(size), layout_(layout) {}

  // The encapsulation header; false (with the problem) when it is not plain CDR.
  bool header() {
    if (size_ < 4)
      return fail("payload of " + std::to_string(size_) + " bytes: shorter than the 4-byte encapsulation header");
    if (data_[0] != 0 || data_[1] > 1) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "%02x%02x", data_[0], data_[1]);
      return fail(std::string("encapsulation 0x") + buf + ": not plain CDR (0x0000 or 0x0001)");
    }
    little_ = data_[1] == 1;
    pos_ = 4;
    return true;
  }

  bool trailer() {
    if (failed_) return false;
    const std::size_t left = size_ - pos_;
    if (left >= 8) {
      return fail("payload of " + std::to_string(size_) + " bytes: " + std::to_string(left) +
                  " bytes after the sample's last field");
    }
    return true;
  }

  template <class U>
  void value(const char* name, std::uint32_t bound) {
    if (failed_) return;
    push(name);
    walk<U>(bound);
    pop();
  }

  bool failed() const { return failed_; }
  const std::string& why() const { return why_; }

  // Reflect<T>::visit calls this for each field: only the type and FieldInfo matter.
  template <class X>
  void operator()(const FieldInfo& fi, const X&) {
    value<std::remove_cvref_t<X>>(fi.name, fi.bound);
  }

 private:
  template <class U>
  void walk(std::uint32_t bound) {
    if constexpr (std::is_same_v<U, bool>) {
      const std::size_t at = pos_;
      std::uint8_t b = 0;
      if (!scalar(&b, 1, CdrFieldKind::kBool)) return;
      if (b > 1) fail_at(at, " = " + std::to_string(b) + ": a boolean byte must be 0 or 1");
    } else if constexpr (std::is_enum_v<U>) {
      std::uint32_t v = 0;
      scalar(&v, 4, CdrFieldKind::kEnum);
    } else if constexpr (std::is_arithmetic_v<U>) {
      U v{};
      scalar(&v, sizeof(U), CdrFieldKind::kScalar);
    } else if constexpr (FixedString<U> || std::is_same_v<U, std::string>) {
      std::uint32_t bnd = bound;
      if constexpr (FixedString<U>) bnd = static_cast<std::uint32_t>(U::max_size);
      string(bnd);
    } else if constexpr (IsStdArray<U>::value) {
      elements<typename U::value_type>(std::tuple_size_v<U>);
    } else if constexpr (IsStdVector<U>::value) {
      using E = typename U::value_type;
      const std::size_t at = pos_;
      std::uint32_t n = 0;
      if (!scalar(&n, 4, CdrFieldKind::kSequenceLength, bound)) return;
      if (bound && n > bound) {
        fail_at(at, ": sequence of " + std::to_string(n) + " elements, bound is " + std::to_string(bound));
        return;
      }
      // Every element takes at least one byte: a length past what is left is a lie, caught
      // before anything walks (or allocates) that many elements.
      if (n > size_ - pos_) {
        fail_at(at, ": sequence of " + std::to_string(n) + " elements in " + std::to_string(size_ - pos_) +
                        " remaining bytes");
        return;
      }
      elements<E>(n);
    } else if constexpr (kIsReflected<U>) {
      static const U proto{};
      Reflect<U>::visit(proto, *this);
    } else {
      static_assert(sizeof(U) == 0, "type not handled by marc::types::cdr_check");
    }
  }

  // n elements of an array or a sequence: those of a fixed-size arithmetic type in one step,
  // the others (bools, enums, strings, structs) one by one, each named by its index.
  template <class E>
  void elements(std::size_t n) {
    if constexpr (std::is_arithmetic_v<E> && !std::is_same_v<E, bool>) {
      if (n > 0) bulk(n, sizeof(E));
    } else {
      for (std::size_t i = 0; i < n && !failed_; ++i) {
        index(static_cast<std::int64_t>(i));
        walk<E>(0);
      }
      index(-1);
    }
  }

  // n elements of a fixed-size arithmetic type, skipped in one step (their values are
  // validate()'s business); the layout names the first.
  void bulk(std::size_t n, std::size_t elem) {
    align(std::min<std::size_t>(elem, 8));
    if (failed_) return;
    if (static_cast<std::uint64_t>(n) * elem > size_ - pos_) {
      fail_at(pos_, ": " + std::to_string(n) + " elements of " + std::to_string(elem) + " bytes in " +
                        std::to_string(size_ - pos_) + " remaining bytes");
      return;
    }
    if (layout_) layout_->push_back(CdrField{joined(), CdrFieldKind::kScalar, pos_, elem, 0});
    pos_ += n * elem;
  }

  void string(std::uint32_t bound) {
    const std::size_t at = pos_;
    std::uint32_t n = 0;
    if (!scalar(&n, 4, CdrFieldKind::kStringLength, bound)) return;
    if (n == 0) return;  // fastcdr and Cyclone both read a length of 0 as ""
    if (bound && n > bound + 1) {
      fail_at(at, ": string of " + std::to_string(n - 1) + " characters, bound is " + std::to_string(bound));
      return;
    }
    if (n > size_ - pos_) {
      fail_at(at,
              ": string of " + std::to_string(n) + " bytes in " + std::to_string(size_ - pos_) + " remaining bytes");
      return;
    }
    const std::uint8_t* s = data_ + pos_;
    if (s[n - 1] != 0) {
      fail_at(at, ": string not NUL-terminated");
      return;
    }
    if (std::memchr(s, 0, n - 1) != nullptr) {
      fail_at(at, ": string contains a NUL character");
      return;
    }
    pos_ += n;
  }

  bool scalar(void* out, std::size_t n, CdrFieldKind kind, std::uint32_t bound = 0) {
    align(std::min<std::size_t>(n, 8));
    if (failed_) return false;
    if (size_ - pos_ < n) {
      fail_at(pos_, ": truncated (" + std::to_string(n) + " bytes needed at offset " + std::to_string(pos_) + ", " +
                        std::to_string(size_ - pos_) + " left)");
      return false;
    }
    if (layout_) layout_->push_back(CdrField{joined(), kind, pos_, n, bound});
    auto* o = static_cast<std::uint8_t*>(out);
    std::memcpy(o, data_ + pos_, n);
    constexpr bool host_little = std::endian::native == std::endian::little;
    if (n > 1 && little_ != host_little) std::reverse(o, o + n);
    pos_ += n;
    return true;
  }

  void align(std::size_t a) {
    const std::size_t rel = pos_ - 4;  // XCDR1 aligns from the first byte after the header
    const std::size_t pad = rel % a ? a - rel % a : 0;
    if (size_ - pos_ < pad) {
      fail_at(pos_, ": truncated (payload ends in alignment padding at offset " + std::to_string(pos_) + ")");
      return;
    }
    pos_ += pad;
  }

  bool fail(std::string why) {
    if (!failed_) {
      failed_ = true;
      why_ = std::move(why);
    }
    return false;
  }
  void fail_at(std::size_t offset, const std::string& what) {
    fail("field '" + joined() + "'" + what + " (byte " + std::to_string(offset) + ")");
  }

  // The field path without allocating: names are the reflection's static strings.
  struct Part {
    const char* name;
    std::int64_t index;  // -1: not an element
  };
  static constexpr int kMaxDepth = 12;
  void push(const char* name) {
    if (depth_ < kMaxDepth) path_[depth_] = Part{name, -1};
    ++depth_;
  }
  void pop() { --depth_; }
  void index(std::int64_t i) {
    if (depth_ > 0 && depth_ <= kMaxDepth) path_[depth_ - 1].index = i;
  }
  std::string joined() const {
    std::string out;
    for (int i = 0; i < depth_ && i < kMaxDepth; ++i) {
      if (!out.empty()) out += '.';
      out += path_[i].name;
      if (path_[i].index >= 0) out += "[" + std::to_string(path_[i].index) + "]";
    }
    return out;
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::vector<CdrField>* layout_;
  std::size_t pos_ = 0;
  bool little_ = true;
  bool failed_ = false;
  std::string why_;
  Part path_[kMaxDepth]{};
  int depth_ = 0;
};

}  // namespace cdr_detail

// true when `data` is a well-formed plain-CDR sample of T (see the top of this file);
// otherwise false with the first problem in `why`.
template <class T>
bool cdr_check(const std::uint8_t* data, std::size_t size, std::string* why = nullptr,
               std::vector<CdrField>* layout = nullptr) {
  cdr_detail::Walker w(data, size, layout);
  if (w.header()) {
    static const T proto{};
    Reflect<T>::visit(proto, w);
    w.trailer();
  }
  if (w.failed() && why) *why = w.why();
  return !w.failed();
}

// Where the checked fields of a well-formed sample sit (empty when it is not well-formed).
template <class T>
std::vector<CdrField> cdr_layout(const std::uint8_t* data, std::size_t size) {
  std::vector<CdrField> out;
  if (!cdr_check<T>(data, size, nullptr, &out)) out.clear();
  return out;
}

}  // namespace marc::types
