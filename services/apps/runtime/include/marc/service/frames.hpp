// The sensor samples of one plant step, gathered into a plant::SensorFrame (the estimator's and
// the monitor's input): from the readings the step's PlantTick carries, or sample by sample
// from the three sensor topics. Samples of a step may arrive in
// any order and interleaved with the next step's; every step not consumed yet is kept (a passive
// reader such as the monitor may lag far behind a lockstep run at 2000+ steps/s, and nothing may
// be lost there), up to kMaxPending steps (then the oldest go, counted). Samples at or below the
// last step consumed are stale and dropped. The steps live in a ring (step n in slot n mod size)
// that doubles only when a pending step would be overwritten: no allocation per step, which
// matters on the estimator's control path.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "marc/plant/sensors.hpp"
#include "marc/types/types.hpp"

namespace marc::service {

class FrameAssembler {
 public:
  static constexpr std::size_t kMaxPending = 1u << 16;
  struct Slot {
    std::uint64_t step = UINT64_MAX;
    plant::SensorFrame frame{};
    std::uint8_t have = 0;  // bit k = SensorModule k arrived
  };

  void add(const sensors::EncoderSample& e);
  void add(const sensors::GpsSample& g);
  void add(const sensors::InsSample& i);
  void add(const sensors::PlantTick& t);  // every reading its samples_mask names
  // The slot of step n (emptied if it held another step).
  Slot& at(std::uint64_t n);
  // Every module of `mask` arrived for step n.
  bool complete(std::uint64_t n, std::uint8_t mask) const;
  // Steps <= n are done: their slots are free, their late samples are dropped.
  void consumed(std::uint64_t n) { consumed_ = n; }
  std::uint64_t dropped() const { return dropped_; }  // steps dropped past kMaxPending
  void reset() {
    *this = FrameAssembler{};
  }

 private:
  bool stale(std::uint64_t n) const { return consumed_ && n <= *consumed_; }
  bool free(const Slot& s) const { return s.step == UINT64_MAX || stale(s.step); }
  void grow();  // doubles the ring, keeping every pending step
  std::vector<Slot> ring_ = std::vector<Slot>(64);  // size: a power of two
  std::uint64_t dropped_ = 0;
  std::optional<std::uint64_t> consumed_;
};

}  // namespace marc::service
