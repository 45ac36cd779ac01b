// A step stamp from the network (a tick, an estimate, a reference) that cannot stall a consumer
// with one sample (issue 23 §2: a tick, estimate or reference stamped far in the future made every
// real later one look old, and the lockstep stalled). A step is taken when it is at most
// `max_jump` ahead of the last one taken, or when it directly follows the last one refused: the
// stream really moved on (the consumer was stopped, the link was down). Older steps are the
// caller's to judge (re-sends). A refusal is counted.
#pragma once

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace marc::service {

// Whether the k-th of a count of refusals is logged: the 1st, 2nd, 4th, 8th... (a flood of
// forged samples is a handful of lines, not one per sample).
inline bool worth_logging(std::uint64_t k) { return k != 0 && (k & (k - 1)) == 0; }

class StepGuard {
 public:
  static constexpr std::uint64_t kDefaultMaxJump = 200;  // 2 s of steps at T_s = 10 ms

  explicit StepGuard(std::uint64_t max_jump = kDefaultMaxJump) : max_jump_(max_jump) {}

  bool admit(std::optional<std::uint64_t> last, std::uint64_t next) {
    if (!last || next <= *last || next - *last <= max_jump_) return true;
    if (refused_ && next == *refused_ + 1) {
      refused_.reset();
      return true;
    }
    refused_ = next;
    ++count_;
    return false;
  }
  std::uint64_t refused() const { return count_; }

 private:
  std::uint64_t max_jump_;
  std::optional<std::uint64_t> refused_;
  std::uint64_t count_ = 0;
};

// The system's step as many sources report it (the planner's from every agent's status), which
// no one source can move (issue 23 §2: one status stamped 2^63 made the planner's step, and with
// it the step of its orders and configuration, jump there). Each source's newest step is kept;
// the system's step is the second highest of them: a step counts once two sources have
// reached it. A forged stamp far ahead, or one source creeping ahead sample by sample, moves
// nothing alone. `set()` takes a step judged elsewhere (a fault vector's window, guarded by its
// own StepGuard). The step never goes back. A source more than `max_jump` ahead of the others
// is counted (a refusal) and false is returned.
class StepQuorum {
 public:
  explicit StepQuorum(std::uint64_t max_jump = StepGuard::kDefaultMaxJump) : max_jump_(max_jump) {}

  bool offer(std::string_view source, std::uint64_t step) {
    auto it = std::find_if(latest_.begin(), latest_.end(), [&](const auto& p) { return p.first == source; });
    if (it != latest_.end()) {
      it->second = std::max(it->second, step);
    } else if (latest_.size() < kMaxSources) {
      latest_.emplace_back(std::string(source), step);
    } else {  // full (a flood of names): the source furthest behind makes room
      auto low = std::min_element(latest_.begin(), latest_.end(),
                                  [](const auto& a, const auto& b) { return a.second < b.second; });
      *low = {std::string(source), step};
    }
    std::uint64_t first = 0, second = 0;
    for (const auto& [src, s] : latest_) {
      if (s >= first) {
        second = first;
        first = s;
      } else if (s > second) {
        second = s;
      }
    }
    current_ = std::max(current_, second);
    if (latest_.size() < 2 || step <= current_ || step - current_ <= max_jump_) return true;
    ++count_;
    return false;
  }
  void set(std::uint64_t step) { current_ = std::max(current_, step); }
  std::uint64_t step() const { return current_; }
  std::uint64_t refused() const { return count_; }

 private:
  static constexpr std::size_t kMaxSources = 32;
  std::uint64_t max_jump_;
  std::uint64_t current_ = 0;
  std::vector<std::pair<std::string, std::uint64_t>> latest_;  // each source's newest step
  std::uint64_t count_ = 0;
};

}  // namespace marc::service
