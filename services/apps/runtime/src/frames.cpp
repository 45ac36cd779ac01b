#include "marc/service/frames.hpp"

namespace marc::service {

FrameAssembler::Slot& FrameAssembler::at(std::uint64_t n) {
  auto [it, fresh] = slots_.try_emplace(n);
  if (fresh) {
    it->second.step = n;
    it->second.frame.step = static_cast<std::int64_t>(n);
    if (slots_.size() > kMaxPending) {
      slots_.erase(slots_.begin());
      ++dropped_;
    }
  }
  return it->second;
}

bool FrameAssembler::complete(std::uint64_t n, std::uint8_t mask) const {
  if (mask == 0) return true;  // nothing was sampled at this step
  const auto it = slots_.find(n);
  return it != slots_.end() && (it->second.have & mask) == mask;
}

void FrameAssembler::add(const sensors::EncoderSample& e) {
  if (stale(e.stamp().step())) return;
  Slot& s = at(e.stamp().step());
  s.frame.enc[e.wheel() - 1u] = {e.omega(), true};  // wheel validated to 1..4 at the edge
  s.have |= static_cast<std::uint8_t>(1u << (e.wheel() - 1u));
}

void FrameAssembler::add(const sensors::GpsSample& g) {
  if (stale(g.stamp().step())) return;
  Slot& s = at(g.stamp().step());
  s.frame.gps.enu = plant::Vector3(g.position()[0], g.position()[1], g.position()[2]);
  s.frame.gps.valid = true;
  s.have |= 1u << 4;
}

void FrameAssembler::add(const sensors::InsSample& i) {
  if (stale(i.stamp().step())) return;
  Slot& s = at(i.stamp().step());
  s.frame.ins.enu = plant::Vector3(i.position()[0], i.position()[1], i.position()[2]);
  s.frame.ins.heading = i.heading();
  s.frame.ins.valid = true;
  s.have |= 1u << 5;
}

}  // namespace marc::service
