// The planner's fault-tolerance parts as units, on a fake clock (issue 17): what only the
// multi-second process tests of tests/integration/fault_tolerance_test.cpp reached before.
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "marc/brains/planner.hpp"
#include "marc/brains/planner_ft.hpp"

using namespace marc::brains;
using namespace std::chrono_literals;

namespace {

SteadyTime at(std::chrono::milliseconds t) { return SteadyTime{} + t; }

const std::function<bool()> yes = [] { return true; };
const std::function<bool()> no = [] { return false; };

PeerView peer(PeerView::Mode mode, int strength, bool lost = false) {
  PeerView p;
  p.seen = true;
  p.lost = lost;
  p.mode = mode;
  p.strength = strength;
  return p;
}

// ---- hot standby --------------------------------------------------------------------------
TEST(StandbyArbiter, APrimaryAndItsStandbySettleTheRoleTakeOverOnLossAndHandBack) {
  using K = StandbyDecision::Kind;
  const auto grace = 2000ms;
  // The standby (50) sees the active primary (100): stays passive.
  EXPECT_EQ(arbitrate(false, 50, peer(PeerView::Mode::kActive, 100), yes, 10ms, grace, "planner").kind, K::kNone);
  // The primary is lost: the standby takes over, from a peer that was active.
  auto d = arbitrate(false, 50, peer(PeerView::Mode::kActive, 100, true), yes, 3000ms, grace, "planner");
  EXPECT_EQ(d.kind, K::kTakeOver);
  EXPECT_TRUE(d.from_peer);
  EXPECT_EQ(d.why, "planner lost (liveliness of its status)");
  // The restarted primary (100) comes back passive and sees the standby active with 50: it takes
  // the role back once in sync...
  EXPECT_EQ(arbitrate(false, 100, peer(PeerView::Mode::kActive, 50), no, 100ms, grace, "planner.standby").kind,
            K::kNone);
  d = arbitrate(false, 100, peer(PeerView::Mode::kActive, 50), yes, 100ms, grace, "planner.standby");
  EXPECT_EQ(d.kind, K::kTakeOver);
  EXPECT_TRUE(d.from_peer);
  // ...not in the middle of the standby's learning session,
  EXPECT_EQ(arbitrate(false, 100, peer(PeerView::Mode::kLearning, 50), yes, 100ms, grace, "planner.standby").kind,
            K::kNone);
  // and the active standby steps down when it sees the stronger primary active.
  d = arbitrate(true, 50, peer(PeerView::Mode::kActive, 100), yes, 5000ms, grace, "planner");
  EXPECT_EQ(d.kind, K::kStepDown);
  EXPECT_EQ(d.why, "planner is active with strength 100");
}

TEST(StandbyArbiter, APeerThatNeverShowsUpIsWaitedForOnlyForTheGrace) {
  using K = StandbyDecision::Kind;
  PeerView none;
  EXPECT_EQ(arbitrate(false, 50, none, yes, 1999ms, 2000ms, "planner").kind, K::kNone);
  const auto d = arbitrate(false, 50, none, yes, 2001ms, 2000ms, "planner");
  EXPECT_EQ(d.kind, K::kTakeOver);
  EXPECT_FALSE(d.from_peer);  // nobody was active: this instance's stored mode holds
  EXPECT_EQ(d.why, "no planner within 2000 ms");
  // A peer standing by with less strength: take the role at once, not after the grace.
  EXPECT_EQ(arbitrate(false, 100, peer(PeerView::Mode::kStandby, 50), yes, 1ms, 2000ms, "p").kind, K::kTakeOver);
  // Two standbys of equal strength: neither takes it from the other before the grace.
  EXPECT_EQ(arbitrate(false, 50, peer(PeerView::Mode::kStandby, 50), yes, 1ms, 2000ms, "p").kind, K::kNone);
  // An active instance with an equal active peer keeps it (ownership breaks the tie on the wire).
  EXPECT_EQ(arbitrate(true, 50, peer(PeerView::Mode::kActive, 50), yes, 1ms, 2000ms, "p").kind, K::kNone);
}

// ---- liveness -----------------------------------------------------------------------------
using Tracker = LivenessTracker<int, int>;  // writer ids and roles as ints

TEST(LivenessTracker, ALeaseExpiringIsALossAndTheSameWriterAliveAgainIsBack) {
  Tracker t;
  EXPECT_FALSE(t.sample("control.1", 3, 101, 4000));  // first seen: nothing to say
  const auto lost = t.liveliness(101, -1);
  ASSERT_TRUE(lost);
  EXPECT_EQ(lost->change, Tracker::Change::kLost);
  EXPECT_EQ(lost->id, "control.1");
  EXPECT_EQ(lost->role, 3);
  EXPECT_TRUE(t.is_lost("control.1"));
  EXPECT_FALSE(t.liveliness(101, -1));  // said once
  const auto back = t.liveliness(101, +1);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->change, Tracker::Change::kBack);
  EXPECT_FALSE(t.is_lost("control.1"));
}

TEST(LivenessTracker, ARestartedAgentIsANewInstanceAndItsPredecessorsLateExpiryIsIgnored) {
  Tracker t;
  t.sample("monitor", 4, 7, 100);
  // Killed and restarted faster than the lease: a new writer before the old one's loss.
  const auto r = t.sample("monitor", 4, 8, 200);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->change, Tracker::Change::kRestarted);
  EXPECT_EQ(r->how, "a new instance (pid 200)");
  EXPECT_FALSE(t.liveliness(7, -1)) << "the old instance's expiry must not make the new one lost";
  EXPECT_FALSE(t.is_lost("monitor"));
  // Lost, then a new instance: back.
  ASSERT_TRUE(t.liveliness(8, -1));
  const auto b = t.sample("monitor", 4, 9, 300);
  ASSERT_TRUE(b);
  EXPECT_EQ(b->change, Tracker::Change::kBack);
  EXPECT_FALSE(t.is_lost("monitor"));
  // A writer never seen with a sample says nothing.
  EXPECT_FALSE(t.liveliness(55, -1));
}

TEST(LivenessTracker, AStarvedPlannerSeesEveryLeaseExpireAtOnceAndEveryAgentBackAfter) {
  Tracker t;
  for (int k = 1; k <= 4; ++k) t.sample("control." + std::to_string(k), 3, 100 + k, 0);
  t.sample("monitor", 4, 200, 0);
  // The planner ran 700 ms late: its DDS delivers every expiry in one pass.
  int lost = 0;
  for (int k = 1; k <= 4; ++k) lost += t.liveliness(100 + k, -1).has_value();
  lost += t.liveliness(200, -1).has_value();
  EXPECT_EQ(lost, 5);
  EXPECT_EQ(t.lost().size(), 5u);
  // And the backlog's assertions after it: every agent back, none a new instance.
  for (int k = 1; k <= 4; ++k) {
    const auto e = t.liveliness(100 + k, +1);
    ASSERT_TRUE(e);
    EXPECT_EQ(e->change, Tracker::Change::kBack);
  }
  ASSERT_TRUE(t.liveliness(200, +1));
  EXPECT_TRUE(t.lost().empty());
}

TEST(LossHold, AStarvedPlannersHoldLastsItsLatenessAndEndsWhenTheAgentIsBack) {
  PlannerState state;
  state.mode = PlannerMode::kRunning;
  state.lost[0] = true;  // control.1 (RL) already lost: control.2 (FL) is the side's last
  const auto now = SteadyTime{} + 10s;
  LivenessEvent fl;
  fl.who = LivenessEvent::Who::kControl;
  fl.alive = false;
  fl.agent = 1;
  fl.name = "control.2";
  for (const bool back : {false, true}) {
    LossHold hold(250ms);
    hold.stretch(now + 700ms + 500ms);  // it knows it ran 700 ms late
    ASSERT_TRUE(hold.hold(state, fl, now)) << "the loss that leaves a side without torque is held";
    ASSERT_TRUE(hold.next_due());
    EXPECT_EQ(*hold.next_due(), now + 1200ms) << "the lateness + 500 ms, not the 250 ms hold";
    EXPECT_TRUE(hold.due(now + 1199ms).empty());
    if (back) {
      ASSERT_TRUE(hold.cancel(1).has_value());
      EXPECT_TRUE(hold.due(now + 5s).empty()) << "back within the hold: the rules never see it";
    } else {
      const auto due = hold.due(now + 1200ms);
      ASSERT_EQ(due.size(), 1u);
      EXPECT_EQ(due[0].loss.name, "control.2");
    }
  }
  // The first loss of a side is never held: its partner still drives it.
  PlannerState calm;
  calm.mode = PlannerMode::kRunning;
  LossHold hold(250ms);
  EXPECT_FALSE(hold.hold(calm, fl, now));
}

// ---- command delivery ---------------------------------------------------------------------
struct Cmd {
  std::uint64_t seq;
  std::string what;
};

TEST(CommandTracker, ACommandIsDoneWhenEveryAgentAcknowledgedItOrALaterOne) {
  CommandTracker<Cmd> t(300ms, 20);
  t.sent(5, {5, "task enable"}, {"control.1", "control.2"}, at(0ms));
  t.sent(6, {6, "learn"}, {"control.1", "control.2"}, at(10ms));
  EXPECT_TRUE(t.acknowledged("control.1", 5).empty());
  // control.2 reports 6: it took 5 and 6; control.1 still owes 6.
  EXPECT_EQ(t.acknowledged("control.2", 6), (std::vector<std::uint64_t>{5}));
  EXPECT_EQ(t.size(), 1u);
  EXPECT_TRUE(t.acknowledged("control.3", 99).empty());  // not asked: no effect
  EXPECT_EQ(t.acknowledged("control.1", 6), (std::vector<std::uint64_t>{6}));
  EXPECT_EQ(t.size(), 0u);
  EXPECT_FALSE(t.next_due());
}

TEST(CommandTracker, AnUnansweredCommandIsResentEveryRetryAndGivenUpAfterTheLastTry) {
  CommandTracker<Cmd> t(300ms, 3);
  t.sent(9, {9, "resume"}, {"control.4", "monitor"}, at(0ms));
  EXPECT_EQ(*t.next_due(), at(300ms));
  EXPECT_TRUE(t.due(at(299ms)).resend.empty());
  auto d = t.due(at(300ms));
  ASSERT_EQ(d.resend.size(), 1u);  // try 2
  EXPECT_EQ(d.resend[0].seq, 9u);
  t.acknowledged("monitor", 9);
  EXPECT_EQ(t.due(at(600ms)).resend.size(), 1u);  // try 3
  d = t.due(at(900ms));
  EXPECT_TRUE(d.resend.empty());
  ASSERT_EQ(d.given_up.size(), 1u);
  EXPECT_EQ(d.given_up[0].seq, 9u);
  EXPECT_EQ(d.given_up[0].tries, 3);
  EXPECT_EQ(d.given_up[0].missing, (std::vector<std::string>{"control.4"}));
  EXPECT_EQ(t.size(), 0u);
  // Nobody to wait for: not tracked.
  t.sent(10, {10, "x"}, {}, at(0ms));
  EXPECT_EQ(t.size(), 0u);
}

}  // namespace
