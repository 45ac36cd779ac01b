// Who may write what: for every topic of the system, its class (what DDS Security's governance
// protects it with) and the roles that may write and read it. One table drives the permissions
// `marc security create` signs (marc/security/grants.hpp), `marc security grants` (the topic
// table of docs/security.md) and the agents' own check of every command's writer (a bus::Reader
// with ReaderHooks::writers_by_role: docs/bus.md, "Who may write"), with security on or off.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace marc::bus {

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
// topic), operator (`marc goal | inject | operator | outcome`: writes goals, injections and
// operator orders, reads every topic) and observer (`marc topic`, `marc record`, `marc chaos`:
// reads every topic, writes none).
const std::vector<std::string_view>& roles();
bool is_role(std::string_view name);  // one of roles()
const std::vector<TopicGrant>& topic_grants();
inline constexpr std::string_view kOperatorRole = "operator";
inline constexpr std::string_view kObserverRole = "observer";
inline constexpr std::string_view kLaunchRole = "launch";

// The row of `topic`, or nullptr for a topic that is not the system's.
const TopicGrant* grant_for(std::string_view topic);
// Whether `role` may write `topic` (false for a topic without a row and for an empty role).
bool may_write(std::string_view role, std::string_view topic);
// A topic that one process writes at a time (its writer role is a single process's: plant,
// estimator, navigator, monitor, planner): a second writer identity on it is reported.
bool single_writer(std::string_view topic);
// A wheel command for `wheel` (1..4) from the participant `name` of `role`: fbl drives every
// wheel; a control agent only its own, by its process name `control.<wheel>` (its hot standby
// `control.<wheel>.standby` too).
bool may_command_wheel(std::string_view name, std::string_view role, int wheel);

}  // namespace marc::bus
