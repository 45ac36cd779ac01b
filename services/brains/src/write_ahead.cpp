#include "marc/brains/write_ahead.hpp"

namespace marc::brains {

WriteAhead write_ahead(const std::vector<Action>& actions, const PlannerState& state, const ModeRecord& saved,
                       const std::string& launch, bool resuming, const std::optional<Controller>& learned) {
  WriteAhead w;
  bool new_order = false;
  for (const auto& a : actions) {
    if (a.kind == ActionKind::kSetSensorR) w.resources = &state.resources;
    new_order = new_order || a.kind == ActionKind::kStartLearning;
    if (a.kind == ActionKind::kStoreController && learned && learned->id == a.controller_id) w.controller = &*learned;
  }
  ModeRecord mode = mode_record(state, saved);
  mode.launch = launch;
  if (new_order && !resuming) {
    mode.order_seq = 0;
    mode.order_step = 0;
    mode.order_budget = 0.0;
  }
  if (!(mode == saved)) w.mode = std::move(mode);
  return w;
}

StoreStatus commit(MemoryStore& store, const WriteAhead& w) {
  if (w.empty()) return {};
  return store.commit(w.resources, w.controller, w.mode ? &*w.mode : nullptr);
}

}  // namespace marc::brains
