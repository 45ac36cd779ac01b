// The write-ahead of a planner's decision (issue 17 item 2: a DDS-free unit beside
// planner_ft.hpp's). A decision that changes the planner's memory — M_r (an exclusion), M_s (a
// learned controller to store) or the mode record (DESIGN.md's state table) — is committed to
// the MemoryStore in one transaction before any of its actions is carried out or logged, so a
// planner killed at any point after it decided restarts with the decision: the exclusion latched,
// the controller stored and the mode that runs it. The planner service computes what to write
// here, commits it, then publishes.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "marc/brains/memory_store.hpp"
#include "marc/brains/planner.hpp"

namespace marc::brains {

struct WriteAhead {
  const ResourceMemory* resources = nullptr;  // M_r (the state's), when an action changes it
  const Controller* controller = nullptr;     // `learned`, when a kStoreController names it
  std::optional<ModeRecord> mode;             // when it differs from the saved one
  bool empty() const { return resources == nullptr && controller == nullptr && !mode; }
};

// What `actions`, decided on `state` (the state after the decision), change of the memory the
// store holds as `saved`. `learned`: the controller a kStoreController of its id stores (none:
// nothing to store, the action then fails). `launch`: the record's MARC_LAUNCH_ID. A new learning
// order (kStartLearning) is decided, not sent: its record has no order fields until the order is
// sent (order_seq 0), unless `resuming` (a restarted planner ordering the stored session again,
// whose fields are kept as `saved` has them). The pointers point into `state` and `learned`.
WriteAhead write_ahead(const std::vector<Action>& actions, const PlannerState& state, const ModeRecord& saved,
                       const std::string& launch, bool resuming, const std::optional<Controller>& learned);

// One transaction; nothing is written when `w` is empty.
[[nodiscard]] StoreStatus commit(MemoryStore& store, const WriteAhead& w);

}  // namespace marc::brains
