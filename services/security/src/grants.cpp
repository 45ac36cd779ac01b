#include "marc/security/grants.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "marc/bus/topics.hpp"

namespace marc::security {

std::string_view to_string(Protection p) {
  switch (p) {
    case Protection::kNone:
      return "none";
    case Protection::kSign:
      return "sign";
    case Protection::kEncrypt:
      return "encrypt";
  }
  return "?";
}

Protection parse_protection(std::string_view s, std::string_view origin) {
  if (s == "none") return Protection::kNone;
  if (s == "sign") return Protection::kSign;
  if (s == "encrypt") return Protection::kEncrypt;
  throw std::invalid_argument(std::string(origin) + ": '" + std::string(s) +
                              "' is not a protection; use none | sign | encrypt");
}

const std::vector<std::string_view>& roles() {
  static const std::vector<std::string_view> r{"plant",   "estimator", "navigator", "monitor",     "planner",
                                               "control", "fbl",       "launch",    kOperatorRole, kObserverRole};
  return r;
}

const std::vector<TopicGrant>& topic_grants() {
  using C = TopicClass;
  static const std::vector<TopicGrant> t{
      {topics::kEncoder.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kGps.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kIns.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kGroundTruth.name, C::kStream, {"plant"}, {"launch"}},
      {topics::kTick.name, C::kStream, {"plant"}, {"estimator", "monitor"}},
      {topics::kEstimate.name, C::kStream, {"estimator"}, {"navigator", "monitor", "control", "fbl"}},
      {topics::kReference.name, C::kStream, {"navigator"}, {"monitor", "control", "fbl", "launch"}},
      {topics::kWheelCommand.name, C::kStream, {"control", "fbl"}, {"plant", "planner"}},
      {topics::kAgentStatus.name,
       C::kStream,
       {"plant", "estimator", "navigator", "monitor", "planner", "control", "fbl"},
       {"planner"}},
      {topics::kMonitorSnapshot.name, C::kStream, {"monitor"}, {}},
      {topics::kControllerMemory.name, C::kCommand, {"planner"}, {"planner", "control"}},
      {topics::kLearnedController.name, C::kCommand, {"control"}, {"planner"}},
      {topics::kActiveController.name, C::kCommand, {"planner"}, {"planner", "control"}},
      {topics::kAgentCommand.name,
       C::kCommand,
       {"planner", kOperatorRole},
       {"navigator", "monitor", "planner", "control", "fbl", "launch"}},
      {topics::kFaultVector.name, C::kCommand, {"monitor"}, {"planner", "launch"}},
      {topics::kGoal.name, C::kCommand, {"navigator", "launch", kOperatorRole}, {"navigator", "launch"}},
      {topics::kSystemConfig.name, C::kCommand, {"planner"}, {"estimator", "monitor", "planner", "launch"}},
      {topics::kFaultInjection.name, C::kCommand, {kOperatorRole}, {"plant"}},
      {topics::kFaultResult.name, C::kCommand, {"plant"}, {}},
  };
  return t;
}

Grant grant_of(std::string_view role) {
  if (std::find(roles().begin(), roles().end(), role) == roles().end()) {
    std::string known;
    for (auto r : roles()) known += (known.empty() ? "" : " ") + std::string(r);
    throw std::invalid_argument("security: role '" + std::string(role) + "' has no grants; the roles are " + known);
  }
  // launch: the supervisor's process also watches the whole system (marc chaos's observer).
  const bool reads_all = role == kOperatorRole || role == kObserverRole || role == "launch";
  Grant g;
  for (const auto& t : topic_grants()) {
    const auto has = [role](const std::vector<std::string_view>& v) {
      return std::find(v.begin(), v.end(), role) != v.end();
    };
    if (has(t.writers)) g.publish.emplace_back(t.topic);
    if (reads_all || has(t.readers)) g.subscribe.emplace_back(t.topic);
  }
  return g;
}

}  // namespace marc::security
