// Least privilege from one table (marc/bus/roles.hpp): what every role may publish and subscribe,
// for the permissions `marc security create` signs, `marc security grants` and the tests.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "marc/bus/roles.hpp"

namespace marc::security {

enum class Protection { kNone, kSign, kEncrypt };
std::string_view to_string(Protection p);
// "none" | "sign" | "encrypt"; throws std::invalid_argument naming `origin` and the values.
Protection parse_protection(std::string_view s, std::string_view origin);

// The table itself is the bus's (marc/bus/roles.hpp): the agents check every command's writer
// against the same rows.
using bus::kObserverRole;
using bus::kOperatorRole;
using bus::roles;
using bus::topic_grants;
using bus::TopicClass;
using bus::TopicGrant;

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
