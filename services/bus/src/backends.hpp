// Internal: the factory functions each backend folder provides, and helpers they share.
#pragma once

#include <unistd.h>

#include <memory>
#include <string>

#include "marc/bus/bus.hpp"

namespace marc::bus {
namespace fastdds {
const char* version();
std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, const ParticipantSettings& s,
                                              std::shared_ptr<const QosFile> qos);
bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why);
}  // namespace fastdds
namespace cyclone {
const char* version();
std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, const ParticipantSettings& s,
                                              std::shared_ptr<const QosFile> qos);
bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why);
}  // namespace cyclone

namespace memory {
std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, std::shared_ptr<const QosFile> qos);
bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why);
}  // namespace memory

// Name of an RTPS vendor id (first two bytes of the vendor id).
std::string vendor_name_of(std::uint8_t hi, std::uint8_t lo);
// Participant user data that marc participants publish, and reading one field back.
std::string participant_user_data(const ParticipantConfig& cfg, Vendor v);
std::string user_data_field(const std::string& user_data, const std::string& key);
// Who a participant with this user data is (known; marc when it is marc's).
WriterIdentity identity_from_user_data(const std::string& user_data);
// On a secure participant (enclave not empty) an entity is also refused when the identity's
// permissions do not grant it: the words to add to a backend's refusal ("" when plain).
std::string not_granted_hint(const std::string& enclave, const std::string& topic, const char* what);
// IPv4 address of a network interface by name ("lo" -> "127.0.0.1"); throws ConfigError.
std::string interface_ipv4(const std::string& name);
}  // namespace marc::bus
