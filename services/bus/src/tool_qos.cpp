#include "marc/bus/tool_qos.hpp"

#include <algorithm>

namespace marc::bus {

Offered weakest_offered(const std::vector<DiscoveredEndpoint>& endpoints, const std::string& topic) {
  Offered o;
  bool all_reliable = true, all_durable = true;
  Duration longest{0};
  for (const auto& e : endpoints) {
    if (!e.is_writer || e.topic != topic) continue;
    ++o.writers;
    longest = std::max(longest, e.deadline);
    all_reliable = all_reliable && e.reliability == Reliability::kReliable;
    all_durable = all_durable && e.durability == Durability::kTransientLocal;
    o.guids.insert(e.guid.str());
    o.vendors.insert(e.vendor);
  }
  if (o.writers > 0 && all_reliable) o.reliability = Reliability::kReliable;
  if (o.writers > 0 && all_durable) o.durability = Durability::kTransientLocal;
  if (o.writers > 0) o.deadline = longest;
  return o;
}

QosProfile tool_qos(const QosFile& file, const std::string& topic, Reliability rel, Durability dur, Duration deadline) {
  QosProfile q;
  if (file.topics().count(topic)) {
    q = file.profile_for_topic(topic);
  } else {
    q.name = "adapted";
    q.depth = 64;
  }
  q.deadline = q.ownership == Ownership::kExclusive ? deadline : kInfinite;
  q.liveliness = LivelinessKind::kAutomatic;
  q.liveliness_lease = kInfinite;
  q.reliability = rel;
  q.durability = dur;
  if (q.history == HistoryKind::kKeepLast) q.depth = std::max(q.depth, 1);
  q.durability_service_depth = std::max(q.durability_service_depth, q.depth);
  return q;
}

}  // namespace marc::bus
