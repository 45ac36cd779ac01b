// Counters from the network that cannot latch the system with one sample (issue 23 §2): command
// sequence numbers are clocks, versions and windows grow by small steps.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>

#include "agents_common.hpp"
#include "marc/service/step_guard.hpp"

using namespace marc;

namespace {

agents::AgentCommand command(std::uint64_t seq, const char* issuer = "planner") {
  agents::AgentCommand c;
  c.seq(seq);
  c.issuer(issuer);
  return c;
}

TEST(CommandInbox, ASeqFromBeyondTheClockIsRefusedCountedAndDoesNotHideTheRealOnes) {
  agents_common::CommandInbox in;
  const auto now = std::chrono::system_clock::now();
  const auto us =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count());
  EXPECT_TRUE(in.accept(command(us), now));  // the planner's first command: its start clock
  EXPECT_FALSE(in.accept(command(std::numeric_limits<std::uint64_t>::max()), now));
  EXPECT_FALSE(in.accept(command(us + 2 * agents_common::CommandInbox::kMaxClockLeadUs), now));
  EXPECT_EQ(in.refused(), 2u);
  EXPECT_EQ(in.ack(), us);                        // not acknowledged: nothing the planner sent looks taken
  EXPECT_TRUE(in.accept(command(us + 1), now));   // the planner's next order still applies
  EXPECT_FALSE(in.accept(command(us + 1), now));  // a re-send: a duplicate, not a refusal
  EXPECT_EQ(in.refused(), 2u);
  // Within the stated skew (another host's clock 59 min ahead): accepted.
  EXPECT_TRUE(in.accept(command(us + agents_common::CommandInbox::kMaxClockLeadUs - 60'000'000, "cli"), now));
  // Small seqs (a test's 1, 2, 3; the CLI's milliseconds) are fine.
  agents_common::CommandInbox small;
  EXPECT_TRUE(small.accept(command(1), now));
  EXPECT_TRUE(small.accept(command(2), now));
}

TEST(PlausibleSuccessor, AnythingFollowsNothingThenOnlySmallStepsForward) {
  using agents_common::plausible_successor;
  EXPECT_TRUE(plausible_successor(std::nullopt, 4294967295u, 1000));
  EXPECT_TRUE(plausible_successor(7, 7, 1000));  // the same (a re-send): the caller decides
  EXPECT_TRUE(plausible_successor(7, 1007, 1000));
  EXPECT_FALSE(plausible_successor(7, 1008, 1000));
  EXPECT_FALSE(plausible_successor(7, 4294967295u, 1000));  // the latch of issue 23
  EXPECT_FALSE(plausible_successor(7, 6, 1000));            // older
}

}  // namespace

namespace {

TEST(StepGuard, OneSampleFarAheadIsRefusedAStreamThatReallyMovedOnIsTaken) {
  service::StepGuard g(200);
  EXPECT_TRUE(g.admit(std::nullopt, 123456));  // anything follows nothing (a consumer joining)
  EXPECT_TRUE(g.admit(100, 101));
  EXPECT_TRUE(g.admit(100, 300));
  EXPECT_TRUE(g.admit(100, 50));              // older: the caller's rule (a re-send)
  EXPECT_FALSE(g.admit(100, 1'000'000'000));  // the forged tick of issue 23
  EXPECT_EQ(g.refused(), 1u);
  EXPECT_TRUE(g.admit(100, 102));  // the real stream goes on
  // A consumer stopped for 5 s: the first step after is refused, its successor taken.
  EXPECT_FALSE(g.admit(102, 602));
  EXPECT_TRUE(g.admit(102, 603));
  EXPECT_EQ(g.refused(), 2u);
}

}  // namespace
