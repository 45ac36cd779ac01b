// Test support: the shipped QoS file, loaded once per test process, and participants of the
// in-memory bus on it (every test its own domain id, so nothing leaks between them).
#pragma once

#include <memory>
#include <string>

#include "marc/bus/bus.hpp"

namespace marc::test {

inline std::shared_ptr<const bus::QosFile> shipped_qos() {
  static const auto q = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  return q;
}

inline std::unique_ptr<bus::Participant> memory_participant(int domain, const std::string& name) {
  return bus::make_participant({bus::Vendor::kMemory, domain, name}, shipped_qos());
}

}  // namespace marc::test
