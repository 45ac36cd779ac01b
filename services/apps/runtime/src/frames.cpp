#include "marc/service/frames.hpp"

namespace marc::service {

FrameAssembler::Slot& FrameAssembler::at(std::uint64_t n) {
  for (;;) {
    Slot& s = ring_[n & (ring_.size() - 1)];
    if (s.step == n) return s;
    if (!free(s)) {  // a pending step lives here
      if (ring_.size() < kMaxPending) {
        grow();
        continue;
      }
      ++dropped_;  // lagging by kMaxPending steps: the older one goes
    }
    s = Slot{};
    s.step = n;
    s.frame.step = static_cast<std::int64_t>(n);
    return s;
  }
}

void FrameAssembler::grow() {
  std::vector<Slot> bigger(ring_.size() * 2);
  // Distinct residues modulo the old size stay distinct modulo twice it: no collisions.
  for (const Slot& s : ring_) {
    if (!free(s)) bigger[s.step & (bigger.size() - 1)] = s;
  }
  ring_.swap(bigger);
}

bool FrameAssembler::complete(std::uint64_t n, std::uint8_t mask) const {
  if (mask == 0) return true;  // nothing was sampled at this step
  if (stale(n)) return false;
  const Slot& s = ring_[n & (ring_.size() - 1)];
  return s.step == n && (s.have & mask) == mask;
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

void FrameAssembler::add(const sensors::PlantTick& t) {
  const auto n = t.stamp().step();
  if (stale(n) || t.samples_mask() == 0) return;
  Slot& s = at(n);
  const auto mask = t.samples_mask();
  for (std::size_t k = 0; k < plant::kWheels; ++k) {
    if ((mask >> k) & 1u) s.frame.enc[k] = {t.enc_omega()[k], true};
  }
  if ((mask >> 4) & 1u) {
    s.frame.gps.enu = plant::Vector3(t.gps_position()[0], t.gps_position()[1], t.gps_position()[2]);
    s.frame.gps.valid = true;
  }
  if ((mask >> 5) & 1u) {
    s.frame.ins.enu = plant::Vector3(t.ins_position()[0], t.ins_position()[1], t.ins_position()[2]);
    s.frame.ins.heading = t.ins_heading();
    s.frame.ins.valid = true;
  }
  s.have |= mask;
}

}  // namespace marc::service
