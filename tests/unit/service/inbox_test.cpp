// Counters from the network that cannot latch the system with one sample (issue 23 §2): command
// sequence numbers are clocks, versions and windows grow by small steps.
#include <gtest/gtest.h>

#include <chrono>
#include <limits>
#include <string>
#include <utility>
#include <vector>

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

TEST(StepQuorum, AForgedStepFarAheadMovesNothing) {
  service::StepQuorum q(200);
  EXPECT_TRUE(q.offer("rogue", std::uint64_t{1} << 63));  // alone: not believed, nothing to compare with
  EXPECT_EQ(q.step(), 0u);
  EXPECT_TRUE(q.offer("plant", 5000));  // the real agents: the step is where they are
  EXPECT_EQ(q.step(), 5000u);
  EXPECT_TRUE(q.offer("estimator", 5010));
  EXPECT_EQ(q.step(), 5010u);
  EXPECT_FALSE(q.offer("rogue", (std::uint64_t{1} << 63) + 5));  // the forged one counts as refused
  EXPECT_EQ(q.step(), 5010u);
  EXPECT_EQ(q.refused(), 1u);
}

TEST(StepQuorum, OneSourceCreepingAheadMovesNothingTwoThatAgreeDo) {
  service::StepQuorum q(200);
  EXPECT_TRUE(q.offer("plant", 5000));  // a planner joining mid-run: the first source alone
  EXPECT_EQ(q.step(), 0u);
  EXPECT_TRUE(q.offer("estimator", 5000));
  EXPECT_EQ(q.step(), 5000u);
  // 100 steps a sample: within max_jump of the others once, then refused every time.
  for (std::uint64_t s = 5100; s <= 9000; s += 100) q.offer("creeper", s);
  EXPECT_EQ(q.step(), 5000u);
  EXPECT_EQ(q.refused(), 38u);  // 5300 .. 9000
  // The system moved on while this planner was stopped: once a second source shows it, it is taken.
  EXPECT_TRUE(q.offer("plant", 8000));
  EXPECT_EQ(q.step(), 8000u);  // the creeper (9000) first, the plant second
  // A step judged elsewhere (a fault vector's window); the step never goes back.
  q.set(10240);
  EXPECT_TRUE(q.offer("plant", 10));
  EXPECT_EQ(q.step(), 10240u);
}

TEST(CommandInbox, EachIssuerIsAcknowledgedByItsOwnEntry) {
  agents_common::CommandInbox in;
  const auto now = std::chrono::system_clock::now();
  const auto us =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count());
  ASSERT_TRUE(in.accept(command(us, "planner"), now));
  // The hot standby's clock started later: its seq is higher than any of the primary's.
  ASSERT_TRUE(in.accept(command(us + 5'000'000, "planner.standby"), now));
  ASSERT_TRUE(in.accept(command(1'700'000'000'000, "cli"), now));  // marc operator: milliseconds
  EXPECT_EQ(in.ack(), us + 5'000'000);  // the highest of any issuer: a primary's command us + 1
                                        // that never arrived would look acknowledged by it
  const auto acks = in.acks();
  ASSERT_EQ(acks.size(), 3u);
  EXPECT_EQ(acks[0], std::make_pair(std::string("cli"), std::uint64_t{1'700'000'000'000}));  // most recent first
  EXPECT_EQ(acks[1], std::make_pair(std::string("planner.standby"), us + 5'000'000));
  EXPECT_EQ(acks[2], std::make_pair(std::string("planner"), us));
  EXPECT_EQ(in.accepted(), 3u);
  EXPECT_FALSE(in.accept(command(us, "planner"), now));  // a duplicate changes nothing
  EXPECT_EQ(in.accepted(), 3u);
  ASSERT_TRUE(in.accept(command(us + 1, "planner"), now));
  EXPECT_EQ(in.acks(1), (std::vector<std::pair<std::string, std::uint64_t>>{{"planner", us + 1}}));
  // Issuers beyond the 4 most recent drop out of the status, not out of the inbox.
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(in.accept(command(10 + i, ("rogue" + std::to_string(i)).c_str()), now));
  EXPECT_EQ(in.acks().size(), 4u);
  EXPECT_FALSE(in.accept(command(us + 1, "planner"), now));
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
