// Least privilege from one table: for every topic of the system, its class (what the governance
// protects it with) and the roles that may write and read it. The table drives the permissions
// `marc security create` signs, `marc security grants` (the topic table of docs/security.md) and
// the tests.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace marc::security {

enum class Protection { kNone, kSign, kEncrypt };
std::string_view to_string(Protection p);
// "none" | "sign" | "encrypt"; throws std::invalid_argument naming `origin` and the values.
Protection parse_protection(std::string_view s, std::string_view origin);

// kStream: the 100 Hz data (sensors, tick, estimate, reference, wheel commands, status);
// kCommand: orders, configuration, controllers, the fault vector, goals, injections.
enum class TopicClass { kStream, kCommand };

struct TopicGrant {
  std::string_view topic;
  TopicClass cls;
  std::vector<std::string_view> writers;  // roles
  std::vector<std::string_view> readers;  // roles, beside the three that read every topic
};

// The roles: the processes' (plant estimator navigator monitor planner control fbl), launch (the
// supervisor's process: its mission writes the goal, it and marc chaos's observer read every
// topic), operator (`marc goal | inject |
// operator | outcome`: writes goals, injections and operator orders, reads every topic) and
// observer (`marc topic`, `marc record`, `marc chaos`: reads every topic, writes none).
const std::vector<std::string_view>& roles();
const std::vector<TopicGrant>& topic_grants();
inline constexpr std::string_view kOperatorRole = "operator";
inline constexpr std::string_view kObserverRole = "observer";

struct Grant {
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};
// What `role` may publish and subscribe; throws std::invalid_argument for an unknown role.
Grant grant_of(std::string_view role);

struct Governance {
  Protection discovery = Protection::kEncrypt;   // discovery_protection_kind, and per topic
  Protection liveliness = Protection::kEncrypt;  // liveliness_protection_kind
  Protection commands = Protection::kEncrypt;    // data and submessages of kCommand topics
  Protection streams = Protection::kEncrypt;     // of kStream topics (docs/security.md: measured)
};

}  // namespace marc::security
