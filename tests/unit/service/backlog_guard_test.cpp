// BacklogGuard (issue 23 §3): after this process did not run, the inputs that queued meanwhile
// are skipped until the first fresh one; a paused stream and a clock offset change nothing.
#include "marc/service/backlog_guard.hpp"

#include <gtest/gtest.h>

namespace marc::service {
namespace {

using namespace std::chrono_literals;
using Clock = BacklogGuard::Clock;

constexpr std::int64_t kMs = 1'000'000;
// The writer's clock 5 s ahead of the reader's (another host): latenesses are negative, and only
// their differences count.
constexpr std::int64_t kOffset = -5'000 * kMs;

// `n` passes 10 ms apart from `t`, each with one input `lateness` late; returns the skips.
int run(BacklogGuard& g, Clock::time_point& t, int n, std::int64_t lateness) {
  int skipped = 0;
  for (int i = 0; i < n; ++i) {
    t += 10ms;
    g.on_pass(t);
    skipped += g.skip(lateness) ? 1 : 0;
  }
  return skipped;
}

TEST(BacklogGuard, ABacklogAfterAStallIsSkippedUntilTheFirstFreshInput) {
  BacklogGuard g({450ms, 30ms});
  Clock::time_point t{};
  EXPECT_EQ(run(g, t, 100, kOffset + 2 * kMs), 0);  // 2 ms on the way: nothing stale
  EXPECT_FALSE(g.take_resumed());

  // SIGSTOP for 2 s: the 200 steps that queued come at once, the oldest 2 s late.
  t += 2s;
  g.on_pass(t);
  EXPECT_TRUE(g.stalled());
  int skipped = 0;
  for (int k = 199; k >= 0; --k) {
    // Steps late by k periods, handed over 0.1 ms apart from the socket buffer.
    const std::int64_t lateness = kOffset + 2 * kMs + k * 10 * kMs;
    if (k != 199) {
      t += 100us;
      g.on_pass(t);
    }
    const bool s = g.skip(lateness);
    skipped += s ? 1 : 0;
    // Stale: more than 30 ms later than the least lateness before the stall (2 ms).
    EXPECT_EQ(s, k * 10 > 30) << "k " << k;
    if (!s) break;
  }
  EXPECT_EQ(skipped, 196);  // k = 199..4; k = 3 (30 ms) is the first answered
  EXPECT_FALSE(g.stalled());
  const auto r = g.take_resumed();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->gap, 2000ms);
  EXPECT_EQ(r->skipped, 196u);
  EXPECT_FALSE(g.take_resumed());  // once
  EXPECT_EQ(g.skipped(), 196u);
  EXPECT_EQ(run(g, t, 50, kOffset + 2 * kMs), 0);  // and on as before
}

TEST(BacklogGuard, APausedStreamOrAGrownDelayIsNoStall) {
  BacklogGuard g({450ms, 30ms});
  Clock::time_point t{};
  EXPECT_EQ(run(g, t, 100, 2 * kMs), 0);
  // The plant stopped for 3 s: the controller still passes every 200 ms (its idle wait).
  for (int i = 0; i < 15; ++i) {
    t += 200ms;
    g.on_pass(t);
  }
  EXPECT_FALSE(g.stalled());
  EXPECT_EQ(run(g, t, 20, 2 * kMs), 0);
  // A delay that grew to 100 ms: late, but no stall of this process, nothing judged.
  EXPECT_EQ(run(g, t, 100, 100 * kMs), 0);
  EXPECT_FALSE(g.take_resumed());
  EXPECT_EQ(g.skipped(), 0u);
}

TEST(BacklogGuard, NothingIsJudgedBeforeTheFirstInputs) {
  BacklogGuard g({450ms, 30ms});
  Clock::time_point t{};
  g.on_pass(t);
  t += 5s;  // a long first wait (the system starting)
  g.on_pass(t);
  EXPECT_FALSE(g.stalled());
  EXPECT_FALSE(g.skip(1000 * kMs));  // the first input, however late, sets the floor
  EXPECT_EQ(g.skipped(), 0u);
}

}  // namespace
}  // namespace marc::service
