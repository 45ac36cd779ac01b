// A realtime controller resumed after its process did not run (SIGSTOP, a starved CPU) finds the
// inputs that queued meanwhile in its socket buffers, and its vendor hands them over one by one:
// answered sample by sample, a 2 s stall of marc-fbl sent 791 commands for steps long past
// (issue 23 §3), which the plant refused as late. BacklogGuard tells such an input apart, with
// time as an argument and no DDS:
//
//   - a stall: the gap since the previous pass is longer than `stall`; the apps pass at every
//     sample and at least once per idle period (200 ms control, 500 ms fbl) while no sample
//     comes, so `stall` is their idle period + 250 ms: a paused stream is no stall;
//   - after a stall, an input is stale when its lateness (the reader's clock when the input is
//     about to be answered - the writer's source timestamp) exceeds the least lateness of the
//     last 64 inputs before the stall by more than `stale`. The
//     difference of two latenesses is free of any offset between the writer's and the reader's
//     clocks (other hosts), so only the transport's delay counts;
//   - the first input that is not stale ends the stall: the backlog is behind it.
// A stream that paused (the plant stopped) resumes with fresh inputs: nothing is skipped. A gap
// without a stall (a network delay that grew) is not judged at all.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <utility>

namespace marc::service {

class BacklogGuard {
 public:
  using Clock = std::chrono::steady_clock;
  struct Params {
    std::chrono::milliseconds stall{450};
    std::chrono::milliseconds stale{30};  // 3 periods: the plant's watchdog budget for a command
  };
  struct Resumed {
    std::chrono::milliseconds gap{0};  // the stall
    std::uint64_t skipped = 0;         // stale inputs not answered
  };

  BacklogGuard() : BacklogGuard(Params{}) {}
  explicit BacklogGuard(Params p) : p_(p) {}

  // A pass begins at `now`.
  void on_pass(Clock::time_point now) {
    if (last_pass_ && now - *last_pass_ > p_.stall && count_ > 0) {
      if (!stalled_) {
        stalled_ = true;
        resumed_ = Resumed{std::chrono::duration_cast<std::chrono::milliseconds>(now - *last_pass_), 0};
      }
    }
    last_pass_ = now;
  }

  // An input about to be answered, `lateness_ns` now - its source timestamp. True: it is
  // stale, skip it.
  bool skip(std::int64_t lateness_ns) {
    if (stalled_) {
      const std::int64_t floor = *std::min_element(lateness_.begin(), lateness_.begin() + count_);
      if (lateness_ns - floor > std::chrono::nanoseconds(p_.stale).count()) {
        ++skipped_;
        ++resumed_.skipped;
        return true;
      }
      stalled_ = false;
      done_ = resumed_;
    }
    lateness_[next_] = lateness_ns;
    next_ = (next_ + 1) % lateness_.size();
    count_ = std::min(count_ + 1, lateness_.size());
    return false;
  }

  // Once, when a stall ended: how long it was and what was skipped.
  std::optional<Resumed> take_resumed() { return std::exchange(done_, std::nullopt); }
  std::uint64_t skipped() const { return skipped_; }
  bool stalled() const { return stalled_; }

 private:
  Params p_;
  std::optional<Clock::time_point> last_pass_;
  std::array<std::int64_t, 64> lateness_{};
  std::size_t next_ = 0, count_ = 0;
  bool stalled_ = false;
  Resumed resumed_;
  std::optional<Resumed> done_;
  std::uint64_t skipped_ = 0;
};

}  // namespace marc::service
