#include "marc/bus/roles.hpp"

#include <algorithm>

#include "marc/bus/topics.hpp"

namespace marc::bus {

const std::vector<std::string_view>& roles() {
  static const std::vector<std::string_view> r{"plant",   "estimator", "navigator", "monitor",     "planner",
                                               "control", "fbl",       kLaunchRole, kOperatorRole, kObserverRole};
  return r;
}

bool is_role(std::string_view name) {
  const auto& r = roles();
  return std::find(r.begin(), r.end(), name) != r.end();
}

const std::vector<TopicGrant>& topic_grants() {
  using C = TopicClass;
  static const std::vector<TopicGrant> t{
      {topics::kEncoder.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kGps.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kIns.name, C::kStream, {"plant"}, {"estimator"}},
      {topics::kGroundTruth.name, C::kStream, {"plant"}, {kLaunchRole}},
      {topics::kTick.name, C::kStream, {"plant"}, {"estimator", "monitor"}},
      {topics::kEstimate.name, C::kStream, {"estimator"}, {"navigator", "monitor", "control", "fbl"}},
      {topics::kReference.name, C::kStream, {"navigator"}, {"monitor", "control", "fbl", kLaunchRole}},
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
       {"navigator", "monitor", "planner", "control", "fbl", kLaunchRole}},
      {topics::kFaultVector.name, C::kCommand, {"monitor"}, {"planner", kLaunchRole}},
      {topics::kGoal.name, C::kCommand, {"navigator", kLaunchRole, kOperatorRole}, {"navigator", kLaunchRole}},
      {topics::kSystemConfig.name, C::kCommand, {"planner"}, {"estimator", "monitor", "planner", kLaunchRole}},
      {topics::kFaultInjection.name, C::kCommand, {kOperatorRole}, {"plant"}},
      {topics::kFaultResult.name, C::kCommand, {"plant"}, {}},
  };
  return t;
}

const TopicGrant* grant_for(std::string_view topic) {
  for (const auto& t : topic_grants()) {
    if (t.topic == topic) return &t;
  }
  return nullptr;
}

bool may_write(std::string_view role, std::string_view topic) {
  const TopicGrant* g = grant_for(topic);
  return g != nullptr && !role.empty() && std::find(g->writers.begin(), g->writers.end(), role) != g->writers.end();
}

bool single_writer(std::string_view topic) {
  const TopicGrant* g = grant_for(topic);
  if (g == nullptr || g->writers.size() != 1) return false;
  const std::string_view w = g->writers.front();
  return w == "plant" || w == "estimator" || w == "navigator" || w == "monitor" || w == "planner";
}

bool may_command_wheel(std::string_view name, std::string_view role, int wheel) {
  if (role == "fbl") return true;
  if (role != "control" || wheel < 1 || wheel > 4) return false;
  // "control.<wheel>" or "control.<wheel>.standby", compared in place: this runs for every wheel
  // command the plant takes (no allocation in the control step).
  constexpr std::string_view kPrefix = "control.";
  if (name.size() < kPrefix.size() + 1 || name.substr(0, kPrefix.size()) != kPrefix) return false;
  if (name[kPrefix.size()] != static_cast<char>('0' + wheel)) return false;
  const std::string_view rest = name.substr(kPrefix.size() + 1);
  return rest.empty() || rest == ".standby";
}

}  // namespace marc::bus
