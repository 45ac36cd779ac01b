#include "marc/brains/planner_ft.hpp"

namespace marc::brains {

StandbyDecision arbitrate(bool active, int own_strength, const PeerView& peer, const std::function<bool()>& in_sync,
                          std::chrono::milliseconds since_start, std::chrono::milliseconds grace,
                          const std::string& peer_name) {
  using Kind = StandbyDecision::Kind;
  const bool live = peer.seen && !peer.lost;
  const bool peer_active = live && peer.mode != PeerView::Mode::kStandby && peer.mode != PeerView::Mode::kStarting;
  const std::string ps = std::to_string(peer.strength);
  if (active) {
    if (peer_active && peer.strength > own_strength) {
      return {Kind::kStepDown, false, peer_name + " is active with strength " + ps};
    }
    return {};
  }
  if (peer_active) {
    // Not in the middle of the peer's learning session: its order and the parts it collects
    // are the peer's (the role comes back when the session is over).
    if (peer.strength < own_strength && peer.mode != PeerView::Mode::kLearning && in_sync()) {
      return {Kind::kTakeOver, true, "taking the role back from " + peer_name + " (strength " + ps + ")"};
    }
    return {};  // a stronger (or equal) active peer has the role
  }
  if (peer.seen && !live) return {Kind::kTakeOver, true, peer_name + " lost (liveliness of its status)"};
  if (live && peer.strength < own_strength) {
    return {Kind::kTakeOver, false, peer_name + " stands by with less strength (" + ps + ")"};
  }
  if (!peer.seen && since_start > grace) {
    return {Kind::kTakeOver, false, "no " + peer_name + " within " + std::to_string(grace.count()) + " ms"};
  }
  return {};
}

}  // namespace marc::brains
