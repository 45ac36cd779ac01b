// Between the IDL types on the wire and the plant library's types, in one place: the plant
// service, the estimator service and the CLI all use these.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "marc/plant/faults.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/types/types.hpp"

namespace marc::service {

// Short names of IDL enum values for the CLI and logs: FAULT_SENSOR_OFF -> sensor_off,
// TARGET_ENC1 -> enc1, MODE_RUNNING -> running (the text after the first '_', lower case).
template <class E>
std::string short_name(E e) {
  const auto& names = types::EnumInfo<E>::kNames;
  const auto i = static_cast<std::size_t>(e);
  if (i >= names.size()) return "unknown(" + std::to_string(i) + ")";
  const std::string_view n = names[i];
  std::string out(n.substr(n.find('_') + 1));
  for (char& c : out) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return out;
}
template <class E>
std::optional<E> parse_short_name(std::string_view s) {
  const auto& names = types::EnumInfo<E>::kNames;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (short_name(static_cast<E>(i)) == s) return static_cast<E>(i);
  }
  return std::nullopt;
}
template <class E>
std::string short_names() {
  std::string out;
  for (std::size_t i = 0; i < types::EnumInfo<E>::kNames.size(); ++i) {
    out += (i ? " | " : "") + short_name(static_cast<E>(i));
  }
  return out;
}

// A fault injection from the wire, checked against what the plant can do.
struct FaultRequest {
  bool clear = false;     // FAULT_CLEAR: remove the faults on `spec.target`
  plant::FaultSpec spec;  // otherwise: the fault to add
};
struct [[nodiscard]] FaultConversion {
  std::optional<FaultRequest> request;
  std::string error;  // names the field, the value and the valid range when request is empty
};
// start_step 0 means "now" (`current_step`); start_time > 0 [s of sim time] starts the fault at
// plant::first_step_at(start_time) instead (giving both is refused; 0 = not given); duration [s]
// becomes whole steps (0 = permanent); for FAULT_ACTUATOR_DELAY the magnitude is the delay in
// control periods (integer 0..63).
FaultConversion to_fault_request(const mission::FaultInjection& f, std::int64_t current_step);

// Entry k of a fault vector: the sensor modules' short names, then "unc" (unmodelled).
std::string network_name(std::size_t k);

// The sensor frame of the tick's step: module k is valid (with the tick's reading) when bit k
// of samples_mask is set, invalid otherwise (docs/services.md, "The sensor frame").
plant::SensorFrame sensor_frame(const sensors::PlantTick& t);

plant::FaultTarget to_plant(mission::FaultTarget t);
plant::SensorModule to_plant(common::SensorModule m);

}  // namespace marc::service
