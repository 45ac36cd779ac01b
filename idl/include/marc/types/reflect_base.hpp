// Vendor-neutral reflection of the IDL types: what marc_idlgen.py emits specializes the two
// templates below; the generic algorithms in types.hpp are written once against them.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace marc::types {

// One field of an IDL struct, as declared (annotations and the trailing unit comment).
struct FieldInfo {
  const char* name;
  bool key;        // @key
  bool has_range;  // @range(min, max) present
  double min;
  double max;
  std::uint32_t bound;  // string<N> / sequence<T, N> bound, or array length; 0 otherwise
  const char* doc;      // the trailing comment: meaning and unit
};

// Reflect<T>::visit(s, v) calls v(FieldInfo, s.field()) for every field in IDL order.
template <class T>
struct Reflect;

// EnumInfo<E>::kNames: enumerator names in declaration order (value = index).
template <class E>
struct EnumInfo;

template <class T, class = void>
struct IsReflected : std::false_type {};
template <class T>
struct IsReflected<T, std::void_t<decltype(Reflect<T>::kTypeName)>> : std::true_type {};
template <class T>
inline constexpr bool kIsReflected = IsReflected<T>::value;

template <class T>
struct IsStdArray : std::false_type {};
template <class E, std::size_t N>
struct IsStdArray<std::array<E, N>> : std::true_type {};

// fastddsgen maps string<N> to a fixed-capacity, non-allocating string class (it truncates on
// assignment, so from_json checks lengths before assigning).
template <class T>
concept FixedString = requires(const T& t) {
  T::max_size;
  t.c_str();
  t.size();
  t.to_string();
};

template <class T>
struct IsStdVector : std::false_type {};
template <class E, class A>
struct IsStdVector<std::vector<E, A>> : std::true_type {};

}  // namespace marc::types
