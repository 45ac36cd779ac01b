// Test support: topic names the bus tests and marc_bus_peer agree on.
#pragma once

#include <string>

#include "marc/types/types.hpp"

namespace marc::test {

// "test/all/marc__sensors__GpsSample": one topic per IDL type for the every-type round trip.
template <class T>
std::string all_types_topic() {
  std::string s(types::Reflect<T>::kTypeName);
  for (auto& c : s) {
    if (c == ':') c = '_';
  }
  return "test/all/" + s;
}

}  // namespace marc::test
