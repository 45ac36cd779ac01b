// marc::types — the one C++ type system of the project (fastddsgen's classes, generated from
// idl/), with generic algorithms written once over the generated reflection:
//   validate()   — the edge check every received sample passes before an agent sees it
//   to_json() / from_json() — `marc topic echo --json`, CLI input, test fixtures
//   fill_pattern() — deterministic, in-range test values that exercise every field
//   TypeEntry    — a type-erased registry entry for generic tools (echo, record, play)
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "marc/types/cdr_check.hpp"
#include "marc/types/reflect_base.hpp"
#include "marc/types/reflect_gen.hpp"

namespace marc::types {

// ---------------------------------------------------------------- validation
// Holds the first problem found. No allocation unless a problem is found (the field path is a
// stack of static names).
class Problem {
 public:
  void push(const char* name) {
    if (depth_ < kMaxDepth) path_[depth_] = name;
    ++depth_;
  }
  void pop() { --depth_; }
  bool found() const { return !what_.empty(); }
  const std::string& what() const { return what_; }
  template <class... A>
  void report(A&&... parts) {
    if (found()) return;
    std::string path;
    for (int i = 0; i < depth_ && i < kMaxDepth; ++i) {
      if (i) path += '.';
      path += path_[i];
    }
    what_ = "field '" + path + "'";
    ((what_ += parts), ...);
  }

 private:
  static constexpr int kMaxDepth = 8;
  const char* path_[kMaxDepth]{};
  int depth_ = 0;
  std::string what_;
};

namespace detail {

inline std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

template <class T>
void check_value(const FieldInfo& fi, const T& x, Problem& p);

struct ValidateVisitor {
  Problem& p;
  template <class X>
  void operator()(const FieldInfo& fi, const X& x) {
    if (p.found()) return;
    p.push(fi.name);
    check_value(fi, x, p);
    p.pop();
  }
};

template <class T>
void check_value(const FieldInfo& fi, const T& x, Problem& p) {
  using U = std::remove_cvref_t<T>;
  if constexpr (std::is_same_v<U, bool>) {
    (void)x;
  } else if constexpr (std::is_floating_point_v<U>) {
    if (!std::isfinite(x)) {
      p.report(" = ", num(x), ": not a finite number");
    } else if (fi.has_range && (x < fi.min || x > fi.max)) {
      p.report(" = ", num(x), ": outside [", num(fi.min), ", ", num(fi.max), "]");
    }
  } else if constexpr (std::is_integral_v<U>) {
    const double v = static_cast<double>(x);
    if (fi.has_range && (v < fi.min || v > fi.max)) {
      p.report(" = ", num(v), ": outside [", num(fi.min), ", ", num(fi.max), "]");
    }
  } else if constexpr (std::is_enum_v<U>) {
    const auto v = static_cast<std::uint64_t>(x);
    if (v >= EnumInfo<U>::kNames.size()) {
      p.report(" = ", std::to_string(v), ": not a value of enum ", std::string(EnumInfo<U>::kTypeName));
    }
  } else if constexpr (FixedString<U>) {
    if (std::memchr(x.c_str(), '\0', x.size()) != nullptr) {
      p.report(": string contains a NUL character");
    }
  } else if constexpr (std::is_same_v<U, std::string>) {
    if (fi.bound && x.size() > fi.bound) {
      p.report(": string of ", std::to_string(x.size()), " characters, bound is ", std::to_string(fi.bound));
    } else if (std::memchr(x.data(), '\0', x.size()) != nullptr) {
      p.report(": string contains a NUL character");
    }
  } else if constexpr (IsStdArray<U>::value || IsStdVector<U>::value) {
    if constexpr (IsStdVector<U>::value) {
      if (fi.bound && x.size() > fi.bound) {
        p.report(": sequence of ", std::to_string(x.size()), " elements, bound is ", std::to_string(fi.bound));
        return;
      }
    }
    for (const auto& e : x) {
      check_value(fi, e, p);
      if (p.found()) return;
    }
  } else if constexpr (kIsReflected<U>) {
    Reflect<U>::visit(x, ValidateVisitor{p});
  } else {
    static_assert(sizeof(U) == 0, "type not handled by marc::types::validate");
  }
}

}  // namespace detail

// Returns true when every field is finite, in its @range, within its bound and a known enum
// value; otherwise false with the first problem in `why` ("field 'stamp.sim_time' = nan: ...").
template <class T>
bool validate(const T& sample, std::string* why = nullptr) {
  Problem p;
  Reflect<T>::visit(sample, detail::ValidateVisitor{p});
  if (p.found() && why) *why = p.what();
  return !p.found();
}

// ---------------------------------------------------------------- JSON
namespace detail {

template <class T>
nlohmann::json value_to_json(const T& x) {
  using U = std::remove_cvref_t<T>;
  if constexpr (std::is_same_v<U, bool> || std::is_arithmetic_v<U>) {
    if constexpr (std::is_same_v<U, char>) {
      return std::string(1, x);
    } else if constexpr (std::is_floating_point_v<U>) {
      if (!std::isfinite(x)) return num(x);  // JSON has no NaN/inf: keep it visible as text
      return x;
    } else {
      return x;
    }
  } else if constexpr (std::is_enum_v<U>) {
    const auto v = static_cast<std::size_t>(x);
    if (v < EnumInfo<U>::kNames.size()) return std::string(EnumInfo<U>::kNames[v]);
    return v;
  } else if constexpr (FixedString<U>) {
    return x.to_string();
  } else if constexpr (std::is_same_v<U, std::string>) {
    return x;
  } else if constexpr (IsStdArray<U>::value || IsStdVector<U>::value) {
    nlohmann::json a = nlohmann::json::array();
    for (const auto& e : x) a.push_back(value_to_json(e));
    return a;
  } else if constexpr (kIsReflected<U>) {
    nlohmann::json o = nlohmann::json::object();
    Reflect<U>::visit(x, [&o](const FieldInfo& fi, const auto& v) { o[fi.name] = value_to_json(v); });
    return o;
  } else {
    static_assert(sizeof(U) == 0, "type not handled by marc::types::to_json");
  }
}

template <class T>
void value_from_json(const FieldInfo& fi, const nlohmann::json& j, T& x, Problem& p);

template <class T>
void set_field(T& s, const nlohmann::json& j, Problem& p) {
  if (!j.is_object()) {
    p.report(": expected a JSON object");
    return;
  }
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    Reflect<T>::visit(s, [&](const FieldInfo& fi, const auto&) {
      if (it.key() == fi.name) known = true;
    });
    if (!known) {
      p.report(": unknown field '", it.key(), "' in ", std::string(Reflect<T>::kTypeName));
      return;
    }
  }
  Reflect<T>::visit(s, [&](const FieldInfo& fi, auto&& v) {
    if (p.found()) return;
    auto it = j.find(fi.name);
    if (it == j.end()) return;  // absent fields keep their value
    p.push(fi.name);
    value_from_json(fi, *it, v, p);
    p.pop();
  });
}

template <class T>
void value_from_json(const FieldInfo& fi, const nlohmann::json& j, T& x, Problem& p) {
  using U = std::remove_cvref_t<T>;
  if constexpr (std::is_same_v<U, bool>) {
    if (!j.is_boolean()) return p.report(": expected true or false");
    x = j.get<bool>();
  } else if constexpr (std::is_same_v<U, char>) {
    if (!j.is_string() || j.get<std::string>().size() != 1) return p.report(": expected 1 char");
    x = j.get<std::string>()[0];
  } else if constexpr (std::is_floating_point_v<U>) {
    if (!j.is_number()) return p.report(": expected a number");
    x = j.get<U>();
  } else if constexpr (std::is_integral_v<U>) {
    if (!j.is_number_integer()) return p.report(": expected an integer");
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<U>::max()))
        return p.report(" = ", std::to_string(v), ": too large for its type");
      x = static_cast<U>(v);
    } else {
      const auto v = j.get<std::int64_t>();
      if (v < static_cast<std::int64_t>(std::numeric_limits<U>::min()) ||
          (v > 0 && static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<U>::max())))
        return p.report(" = ", std::to_string(v), ": out of range for its type");
      x = static_cast<U>(v);
    }
  } else if constexpr (std::is_enum_v<U>) {
    if (!j.is_string()) return p.report(": expected one of the names of ", std::string(EnumInfo<U>::kTypeName));
    const auto name = j.get<std::string>();
    const auto& names = EnumInfo<U>::kNames;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == name) {
        x = static_cast<U>(i);
        return;
      }
    }
    std::string list;
    for (auto n : names) list += (list.empty() ? "" : ", ") + std::string(n);
    p.report(" = '", name, "': not one of ", list);
  } else if constexpr (FixedString<U>) {
    if (!j.is_string()) return p.report(": expected a string");
    const auto v = j.get<std::string>();
    if (v.size() > U::max_size)
      return p.report(": string of ", std::to_string(v.size()), " characters, bound is ", std::to_string(U::max_size));
    x = v;
  } else if constexpr (std::is_same_v<U, std::string>) {
    if (!j.is_string()) return p.report(": expected a string");
    x = j.get<std::string>();
  } else if constexpr (IsStdArray<U>::value) {
    if (!j.is_array() || j.size() != x.size())
      return p.report(": expected an array of ", std::to_string(x.size()), " elements");
    for (std::size_t i = 0; i < x.size() && !p.found(); ++i) value_from_json(fi, j[i], x[i], p);
  } else if constexpr (IsStdVector<U>::value) {
    if (!j.is_array()) return p.report(": expected an array");
    x.resize(j.size());
    for (std::size_t i = 0; i < x.size() && !p.found(); ++i) value_from_json(fi, j[i], x[i], p);
  } else if constexpr (kIsReflected<U>) {
    set_field(x, j, p);
  } else {
    static_assert(sizeof(U) == 0, "type not handled by marc::types::from_json");
  }
}

}  // namespace detail

template <class T>
nlohmann::json to_json(const T& sample) {
  return detail::value_to_json(sample);
}

// Reads the fields present in `j` into `out` (absent fields keep their value), then validates.
template <class T>
bool from_json(const nlohmann::json& j, T& out, std::string* why = nullptr) {
  Problem p;
  T tmp = out;
  detail::set_field(tmp, j, p);
  if (p.found()) {
    if (why) *why = p.what();
    return false;
  }
  if (!validate(tmp, why)) return false;
  out = std::move(tmp);
  return true;
}

// ---------------------------------------------------------------- test pattern
namespace detail {

struct Lcg {
  std::uint64_t s;
  std::uint64_t next() {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    return s >> 11;
  }
  double unit() { return static_cast<double>(next() & ((1ULL << 52) - 1)) / (1ULL << 52); }
};

template <class T>
void fill_value(const FieldInfo& fi, T& x, Lcg& g) {
  using U = std::remove_cvref_t<T>;
  if constexpr (std::is_same_v<U, bool>) {
    x = (g.next() & 1) != 0;
  } else if constexpr (std::is_floating_point_v<U>) {
    const double lo = fi.has_range ? fi.min : -1.0e3, hi = fi.has_range ? fi.max : 1.0e3;
    x = static_cast<U>(lo + (hi - lo) * g.unit());
  } else if constexpr (std::is_integral_v<U>) {
    double lo = static_cast<double>(std::numeric_limits<U>::min());
    double hi = static_cast<double>(std::numeric_limits<U>::max());
    if (fi.has_range) lo = fi.min, hi = fi.max;
    const auto span = static_cast<std::uint64_t>(hi - lo);
    const std::uint64_t r = span == std::numeric_limits<std::uint64_t>::max() ? g.next() : g.next() % (span + 1);
    x = static_cast<U>(static_cast<std::int64_t>(lo) + static_cast<std::int64_t>(r));
  } else if constexpr (std::is_enum_v<U>) {
    x = static_cast<U>(g.next() % EnumInfo<U>::kNames.size());
  } else if constexpr (std::is_same_v<U, std::string> || FixedString<U>) {
    const std::size_t n = fi.bound ? (g.next() & 1 ? fi.bound : g.next() % (fi.bound + 1)) : 8;
    std::string v(n, ' ');
    for (auto& c : v) c = static_cast<char>('a' + g.next() % 26);
    x = v;
  } else if constexpr (IsStdArray<U>::value) {
    for (auto& e : x) fill_value(fi, e, g);
  } else if constexpr (IsStdVector<U>::value) {
    const std::size_t cap = fi.bound ? fi.bound : 8;
    const std::size_t n = g.next() & 1 ? cap : g.next() % (cap + 1);
    x.resize(n);
    for (auto& e : x) fill_value(fi, e, g);
  } else if constexpr (kIsReflected<U>) {
    Reflect<U>::visit(x, [&g](const FieldInfo& f, auto&& v) { fill_value(f, v, g); });
  } else {
    static_assert(sizeof(U) == 0, "type not handled by marc::types::fill_pattern");
  }
}

}  // namespace detail

// Fills every field with deterministic pseudo-random values inside their @range and bounds
// (strings and sequences at full bound for about half the seeds).
template <class T>
void fill_pattern(T& sample, std::uint64_t seed) {
  detail::Lcg g{seed * 0x9E3779B97F4A7C15ULL + 1};
  Reflect<T>::visit(sample, [&g](const FieldInfo& f, auto&& v) { detail::fill_value(f, v, g); });
}

// ---------------------------------------------------------------- registry
// Type-erased operations on one IDL struct, for tools that handle any topic.
struct TypeEntry {
  std::string_view name;
  bool keyed;
  void* (*create)();
  void (*destroy)(void*);
  nlohmann::json (*to_json)(const void*);
  bool (*from_json)(const nlohmann::json&, void*, std::string*);
  bool (*validate)(const void*, std::string*);
  void (*fill)(void*, std::uint64_t);
  bool (*equal)(const void*, const void*);
  // Classic CDR (XCDR1), little endian, with the 4-byte encapsulation header: the bytes both
  // vendors put on the wire for these @final types.
  bool (*serialize)(const void*, std::vector<std::uint8_t>&);
  // cdr_check() first (a malformed payload never reaches fastcdr), then fastcdr; false on any
  // problem, never an exception. The sample may be partly written when it returns false.
  bool (*deserialize)(const std::uint8_t*, std::size_t, void*);
  // The structural check alone (marc/types/cdr_check.hpp), with the problem in `why`.
  bool (*check_cdr)(const std::uint8_t*, std::size_t, std::string*);
  std::vector<CdrField> (*cdr_layout)(const std::uint8_t*, std::size_t);
  // A hash of the @key fields' values (0 for a type without keys): the instance a sample
  // belongs to, for a backend that keeps history per instance (the in-memory bus).
  std::uint64_t (*key_hash)(const void*);
  // The type's own IDL (it, and the structs and enums it uses, dependencies first, fully scoped):
  // a recording's schema for its channels (docs/recording.md), ~0.2-1.2 KB instead of all 17 KB.
  std::string_view schema_idl;
  // FNV-1a 64 of what the bytes depend on (field names, types, bounds, enumerators; not @range),
  // as the generator computed it: the same on both sides means the same layout.
  std::uint64_t layout_hash;
};

const std::vector<TypeEntry>& type_registry();
const TypeEntry* find_type(std::string_view name);
template <class T>
const TypeEntry& entry_of() {
  return *find_type(Reflect<T>::kTypeName);
}

// The IDL source text of every type (for self-describing recordings).
std::string_view idl_text();

}  // namespace marc::types
