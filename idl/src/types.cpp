#include "marc/types/types.hpp"

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>
#include <fastcdr/exceptions/Exception.h>

#include <algorithm>

namespace marc::types {
namespace {

template <class T>
bool serialize_cdr(const void* p, std::vector<std::uint8_t>& out) {
  const T& s = *static_cast<const T*>(p);
  out.resize(T::getMaxCdrSerializedSize() + 4);
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(out.data()), out.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    ser.serialize_encapsulation();
    s.serialize(ser);
  } catch (const eprosima::fastcdr::exception::Exception&) {
    return false;
  }
  out.resize(ser.getSerializedDataLength());
  return true;
}

template <class T>
bool deserialize_cdr(const std::uint8_t* data, std::size_t size, void* p) {
  if (!cdr_check<T>(data, size)) return false;
  // FastBuffer wants a mutable pointer; deserialization only reads.
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(const_cast<std::uint8_t*>(data)), size);
  eprosima::fastcdr::Cdr des(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  try {
    des.read_encapsulation();
    static_cast<T*>(p)->deserialize(des);
  } catch (...) {  // fastcdr's own exceptions, and bad_alloc / length_error from a resize
    return false;
  }
  return true;
}

// FNV-1a over the @key fields in IDL order (top-level keys: the only kind our IDL has).
struct KeyHasher {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const std::uint8_t*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  template <class X>
  void operator()(const FieldInfo& fi, const X& x) {
    if (!fi.key) return;
    using U = std::remove_cvref_t<X>;
    if constexpr (std::is_arithmetic_v<U> || std::is_enum_v<U>) {
      bytes(&x, sizeof x);
    } else if constexpr (std::is_same_v<U, std::string> || FixedString<U>) {
      bytes(x.c_str(), x.size());
      bytes("", 1);  // "ab"+"c" differs from "a"+"bc"
    }
    // Struct, array and sequence keys do not occur in idl/ and are not hashed: KeyHash.* tells
    // the instances of every keyed type apart, so a new key of such a kind fails there.
  }
};

template <class T>
std::uint64_t key_hash(const void* p) {
  if constexpr (!Reflect<T>::kKeyed) {
    (void)p;
    return 0;
  } else {
    KeyHasher k;
    Reflect<T>::visit(*static_cast<const T*>(p), k);
    return k.h;
  }
}

template <class T>
TypeEntry make_entry() {
  return TypeEntry{
      Reflect<T>::kTypeName,
      Reflect<T>::kKeyed,
      [] { return static_cast<void*>(new T()); },
      [](void* p) { delete static_cast<T*>(p); },
      [](const void* p) { return to_json(*static_cast<const T*>(p)); },
      [](const nlohmann::json& j, void* p, std::string* why) { return from_json(j, *static_cast<T*>(p), why); },
      [](const void* p, std::string* why) { return validate(*static_cast<const T*>(p), why); },
      [](void* p, std::uint64_t seed) { fill_pattern(*static_cast<T*>(p), seed); },
      [](const void* a, const void* b) { return *static_cast<const T*>(a) == *static_cast<const T*>(b); },
      &serialize_cdr<T>,
      &deserialize_cdr<T>,
      [](const std::uint8_t* d, std::size_t n, std::string* why) { return cdr_check<T>(d, n, why); },
      &cdr_layout<T>,
      &key_hash<T>,
      Reflect<T>::kSchemaIdl,
      Reflect<T>::kLayoutHash,
  };
}

}  // namespace

const std::vector<TypeEntry>& type_registry() {
#define MARC_ENTRY(T) make_entry<T>(),
  static const std::vector<TypeEntry> reg{MARC_FOR_EACH_TYPE(MARC_ENTRY)};
#undef MARC_ENTRY
  return reg;
}

const TypeEntry* find_type(std::string_view name) {
  const auto& reg = type_registry();
  auto it = std::find_if(reg.begin(), reg.end(), [&](const TypeEntry& e) { return e.name == name; });
  return it == reg.end() ? nullptr : &*it;
}

std::string_view idl_text() {
  static const char* const text =
#include "marc/types/idl_text.inc"
      ;
  return text;
}

}  // namespace marc::types
