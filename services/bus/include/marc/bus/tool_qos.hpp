// What the tools (`marc topic`, `marc record`, `marc play`) read and write a topic with, in one
// place: the weakest policies the discovered writers of a topic all offer (so a tool's reader
// matches every one of them, and gets their history when they all keep it), and the profile a
// tool's endpoint uses for a reliability and durability.
#pragma once

#include <set>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"

namespace marc::bus {

struct Offered {
  int writers = 0;                                     // discovered writers of the topic
  Reliability reliability = Reliability::kBestEffort;  // kReliable when every one is reliable
  Durability durability = Durability::kVolatile;       // kTransientLocal when every one keeps history
  Duration deadline = kInfinite;                       // the longest period offered (kInfinite when one offers none)
  std::set<std::string> guids, vendors;
};

// Over the writers of `topic` among `endpoints`. No writer: best effort, volatile.
Offered weakest_offered(const std::vector<DiscoveredEndpoint>& endpoints, const std::string& topic);

// The system profile when the topic has one (its ownership, history and lifespan), else a keep-last
// 64 "adapted" profile; no liveliness requirement; `rel` and `dur` as given (what the writers
// offer, or what was recorded). No deadline either, except on an EXCLUSIVE topic: there
// `deadline` (what the writers offer, Offered::deadline) is what hands a dead owner's instance to
// the next writer — without it a Fast DDS tool kept a killed owner for the 3 s participant lease
// while the plant had moved on within 128-382 ms (issue 23 §6).
QosProfile tool_qos(const QosFile& file, const std::string& topic, Reliability rel, Durability dur,
                    Duration deadline = kInfinite);

}  // namespace marc::bus
