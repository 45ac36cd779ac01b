// Vendor-neutral QoS profiles (qos/*.qos.yaml), read once and applied identically by both
// backends. A profile names a role (stream, state_durable, events, ...); topics map to profiles.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace marc::bus {

using Duration = std::chrono::nanoseconds;
inline constexpr Duration kInfinite = Duration::max();

// Start-up/configuration failure: the message names the file, the line, the key and the fix.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class Reliability { kBestEffort, kReliable };
enum class Durability { kVolatile, kTransientLocal };
enum class HistoryKind { kKeepLast, kKeepAll };
enum class LivelinessKind { kAutomatic, kManualByParticipant, kManualByTopic };
enum class Ownership { kShared, kExclusive };

struct QosProfile {
  std::string name;
  Reliability reliability = Reliability::kBestEffort;
  Duration max_blocking_time = std::chrono::milliseconds(100);
  Durability durability = Durability::kVolatile;
  HistoryKind history = HistoryKind::kKeepLast;
  std::int32_t depth = 1;
  // durability_service: Cyclone serves TRANSIENT_LOCAL late joiners from this history
  // (it defaults to depth 1 there); set equal to `depth` unless the file says otherwise.
  std::int32_t durability_service_depth = 1;
  Duration deadline = kInfinite;
  LivelinessKind liveliness = LivelinessKind::kAutomatic;
  Duration liveliness_lease = kInfinite;
  // Not a DDS policy: marc::bus asserts the liveliness of a writer of this (manual_by_topic)
  // profile this often (0: never). For the profiles that detect dead processes: Fast DDS 2.9
  // keeps an AUTOMATIC writer of a killed process alive on its readers for as long as any other
  // participant of the domain asserts its own automatic liveliness (eProsima/Fast-DDS#4373,
  // fixed in 2.10.x / 2.13.x, not in Debian's 2.9.1): seen as a 200 ms lease expiring at the
  // 3 s participant lease. Writers and readers must both be manual_by_topic for Fast DDS to
  // track the writer by itself (an AUTOMATIC reader of a manual writer still is not).
  Duration liveliness_assert = Duration::zero();
  Ownership ownership = Ownership::kShared;
  std::int32_t ownership_strength = 0;
  Duration latency_budget = Duration::zero();
  Duration lifespan = kInfinite;
  std::int32_t max_samples = -1;  // -1 = unlimited
  std::int32_t max_instances = -1;
  std::int32_t max_samples_per_instance = -1;

  bool operator==(const QosProfile& o) const = default;
  // Same policies, ignoring the name (what a backend read back from an entity vs the file).
  bool same_policies(const QosProfile& o) const;
  // One policy per line, e.g. "reliability: reliable" (used in mismatch reports).
  std::string describe() const;
};

// Participant-level, vendor-neutral transport and discovery settings.
struct ParticipantSettings {
  std::string interface = "lo";                       // name of the one network interface to use
  bool multicast = false;                             // multicast discovery (false: unicast peers)
  std::vector<std::string> peers{"127.0.0.1"};        // unicast discovery peers (IPv4)
  Duration lease_duration = std::chrono::seconds(3);  // participant liveliness lease
  Duration announcement_period = std::chrono::milliseconds(500);
  Duration heartbeat_period = std::chrono::milliseconds(100);  // reliable writers
  int max_participants_per_host = 48;                          // unicast port probing range (both vendors)
  // UDP socket receive buffer to ask for, in bytes (both vendors; the kernel caps it at
  // net.core.rmem_max). Cyclone's default is 1 MiB; Fast DDS 2.9 keeps the OS default
  // (208 KiB here), and a Fast DDS recorder of a lockstep run lost samples with it.
  std::int64_t receive_buffer = 1 << 20;
  // No shared-memory setting: the Fast DDS backend always runs UDPv4 only with data sharing
  // off, because its SHM files survive a SIGKILL and break later runs (docs/bus.md).
};

// The QoS file's `security:` section: what DDS Security's governance protects each class of
// topic with (bus::TopicClass) — "none" | "sign" | "encrypt". `marc security create` signs it
// into the keystore's governance; a plain system does not read it.
struct GovernanceSettings {
  std::string discovery = "encrypt";  // discovery and liveliness
  std::string commands = "encrypt";   // orders, configuration, controllers, goals, injections
  std::string streams = "encrypt";    // the 100 Hz data (docs/security.md: measured)
  int line = 0;                       // of the section in the file (0: not given)
};

class QosFile {
 public:
  // Loads and checks a profile file; throws ConfigError naming file:line, key and the fix.
  static QosFile load(const std::string& path);
  static QosFile parse(const std::string& text, const std::string& origin);
  // The default file: $MARC_QOS_FILE, else <source>/qos/marc.qos.yaml, else the installed copy.
  static std::string default_path();

  const QosProfile& profile(const std::string& name) const;  // throws ConfigError if unknown
  // What the topic's writers offer (also what a reader asks that wants all the writer keeps:
  // its reliability, its durable history). Throws ConfigError if the topic has no profile.
  const QosProfile& profile_for_topic(const std::string& topic) const;
  // What a plain reader of the topic asks: the topic's `reader:` profile where the file gives
  // one (`topic: {writer: A, reader: B}`), else the writer's.
  const QosProfile& reader_profile_for_topic(const std::string& topic) const;
  bool has_profile(const std::string& name) const { return profiles_.count(name) != 0; }
  const std::map<std::string, QosProfile>& profiles() const { return profiles_; }
  const std::map<std::string, std::string>& topics() const { return topics_; }
  const ParticipantSettings& participant() const { return participant_; }
  ParticipantSettings& participant() { return participant_; }
  const GovernanceSettings& governance() const { return governance_; }
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
  std::map<std::string, QosProfile> profiles_;
  std::map<std::string, std::string> topics_;         // topic -> profile (its writers')
  std::map<std::string, std::string> reader_topics_;  // topic -> its plain readers' profile, if not the same
  ParticipantSettings participant_;
  GovernanceSettings governance_;
};

// DDS request-offered compatibility: the first policy of `requested` (a reader's) that the
// `offered` (a writer's) does not satisfy — "reliability", "durability", "deadline",
// "liveliness", "ownership", "latency_budget" — or nullptr when they match.
const char* unmet_request(const QosProfile& offered, const QosProfile& requested);

// "250ms", "2s", "1.5s", "100us", "infinite" -> Duration; nullopt when malformed.
std::optional<Duration> parse_duration(const std::string& text);
std::string format_duration(Duration d);
// The policies' names as the QoS file writes them (and the recordings' channel metadata).
inline std::string_view reliability_name(Reliability r) {
  return r == Reliability::kReliable ? "reliable" : "best_effort";
}
inline std::string_view durability_name(Durability d) {
  return d == Durability::kTransientLocal ? "transient_local" : "volatile";
}

}  // namespace marc::bus
