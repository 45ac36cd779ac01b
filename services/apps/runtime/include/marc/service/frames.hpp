// The sensor samples of one plant step, gathered from the three sensor topics into a
// plant::SensorFrame (the estimator's and the monitor's input). Samples of a step may arrive in
// any order and interleaved with the next step's; a ring keeps the last 16 steps. Samples at or
// below the last step consumed are stale and dropped.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "marc/plant/sensors.hpp"
#include "marc/types/types.hpp"

namespace marc::service {

class FrameAssembler {
 public:
  static constexpr std::size_t kRing = 16;
  struct Slot {
    std::uint64_t step = UINT64_MAX;
    plant::SensorFrame frame{};
    std::uint8_t have = 0;  // bit k = SensorModule k arrived
  };

  void add(const sensors::EncoderSample& e);
  void add(const sensors::GpsSample& g);
  void add(const sensors::InsSample& i);
  // The slot of step n (emptied if it held another step).
  Slot& at(std::uint64_t n);
  // Every module of `mask` arrived for step n.
  bool complete(std::uint64_t n, std::uint8_t mask) const;
  // Steps <= n are done: their late samples are dropped.
  void consumed(std::uint64_t n) { consumed_ = n; }
  void reset() {
    *this = FrameAssembler{};
  }

 private:
  bool stale(std::uint64_t n) const { return consumed_ && n <= *consumed_; }
  std::array<Slot, kRing> ring_{};
  std::optional<std::uint64_t> consumed_;
};

}  // namespace marc::service
