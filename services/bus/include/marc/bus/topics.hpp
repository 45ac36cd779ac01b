// The system's topics: name and type, in one place. QoS per topic comes from the QoS file's
// `topics:` table (qos/marc.qos.yaml), so a deployment can retune without a rebuild.
#pragma once

#include <string_view>
#include <vector>

#include "marc/types/types.hpp"

namespace marc::topics {

template <class T>
struct Topic {
  using Type = T;
  std::string_view name;
};

inline constexpr Topic<sensors::EncoderSample> kEncoder{"marc/sensors/encoder"};
inline constexpr Topic<sensors::GpsSample> kGps{"marc/sensors/gps"};
inline constexpr Topic<sensors::InsSample> kIns{"marc/sensors/ins"};
inline constexpr Topic<sensors::GroundTruth> kGroundTruth{"marc/sim/ground_truth"};
inline constexpr Topic<sensors::PlantTick> kTick{"marc/sim/tick"};
inline constexpr Topic<estimation::StateEstimate> kEstimate{"marc/estimation/state"};
inline constexpr Topic<estimation::Reference> kReference{"marc/estimation/reference"};
inline constexpr Topic<control::WheelCommand> kWheelCommand{"marc/control/wheel_command"};
inline constexpr Topic<control::Controller> kControllerMemory{"marc/control/controller"};
inline constexpr Topic<control::Controller> kLearnedController{"marc/control/learned"};
inline constexpr Topic<control::ActiveController> kActiveController{"marc/control/active"};
inline constexpr Topic<agents::AgentCommand> kAgentCommand{"marc/agents/command"};
inline constexpr Topic<agents::AgentStatus> kAgentStatus{"marc/agents/status"};
inline constexpr Topic<monitor::FaultVector> kFaultVector{"marc/monitor/fault_vector"};
inline constexpr Topic<monitor::MonitorSnapshot> kMonitorSnapshot{"marc/monitor/snapshot"};
inline constexpr Topic<mission::Goal> kGoal{"marc/mission/goal"};
inline constexpr Topic<mission::SystemConfig> kSystemConfig{"marc/mission/system_config"};
inline constexpr Topic<mission::FaultInjection> kFaultInjection{"marc/mission/fault_injection"};
inline constexpr Topic<mission::FaultResult> kFaultResult{"marc/mission/fault_result"};

struct TopicInfo {
  std::string_view name;
  std::string_view type;
};

// Every topic above, for tools that take a topic name (echo, hz, record).
inline const std::vector<TopicInfo>& all() {
  static const std::vector<TopicInfo> list = [] {
    std::vector<TopicInfo> v;
    auto add = [&v](auto t) { v.push_back({t.name, types::Reflect<typename decltype(t)::Type>::kTypeName}); };
    add(kEncoder), add(kGps), add(kIns), add(kGroundTruth), add(kTick), add(kEstimate), add(kReference);
    add(kWheelCommand), add(kControllerMemory), add(kLearnedController), add(kActiveController);
    add(kAgentCommand), add(kAgentStatus), add(kFaultVector), add(kMonitorSnapshot), add(kGoal);
    add(kSystemConfig), add(kFaultInjection), add(kFaultResult);
    return v;
  }();
  return list;
}

// The type of a system topic (nullptr for any other): the one topic -> type lookup of the tools.
inline const types::TypeEntry* system_type(std::string_view topic) {
  for (const auto& t : all()) {
    if (t.name == topic) return types::find_type(t.type);
  }
  return nullptr;
}

}  // namespace marc::topics
