// The planner's assembly of the 4 control agents' learned parts into one controller, and its
// collection of them as they come (LearnedParts: a DDS-free unit, issue 17 item 2).
#include <gtest/gtest.h>

#include "agents_common.hpp"

namespace marc {
namespace {

std::array<control::Controller, 4> parts() {
  std::array<control::Controller, 4> p;
  for (std::size_t k = 0; k < 4; ++k) {
    brains::Controller c;
    c.weights.assign(100, -1.0);  // the other agents' blocks: not meant
    for (std::size_t i = 0; i < 25; ++i)
      c.weights[25 * k + i] = static_cast<double>(k + 1) + 0.01 * static_cast<double>(i);
    c.provenance.parent_id = "1";
    c.metrics.learning_episodes = 6;
    c.metrics.mse_v = 0.0123;
    c.metrics.mse_omega = 0.0456;
    p[k] = agents_common::to_idl(c, 0);
    p[k].part(static_cast<std::uint8_t>(k + 1));
    p[k].session(2);
    p[k].learned_by("control." + std::to_string(k + 1));
  }
  return p;
}

TEST(AssembleParts, BlockKComesFromPartK) {
  const brains::Controller c = agents_common::assemble_parts(parts());
  ASSERT_EQ(c.weights.size(), 100u);
  for (std::size_t k = 0; k < 4; ++k) {
    for (std::size_t i = 0; i < 25; ++i) {
      EXPECT_EQ(c.weights[25 * k + i], static_cast<double>(k + 1) + 0.01 * static_cast<double>(i)) << k << " " << i;
    }
  }
  EXPECT_EQ(c.metrics.learning_episodes, 6);
  EXPECT_EQ(c.provenance.parent_id, "1");
  EXPECT_TRUE(c.metrics.converged);
}

TEST(AssembleParts, AgentsThatSawADifferentSessionAreRefused) {
  auto p = parts();
  p[2].mse_v(0.0124);
  try {
    (void)agents_common::assemble_parts(p);
    FAIL() << "accepted disagreeing parts";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("part 3 (control.3)"), std::string::npos) << e.what();
  }
  p = parts();
  p[1].episodes(5);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[3].session(3);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[0].part(2);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[1].weights(std::vector<double>(99, 0.0));
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
}

// Parts stamped at `step` (the learned topic keeps its history: a restarted planner also gets
// the parts of sessions before the order in force).
std::array<control::Controller, 4> parts_at(std::uint64_t step) {
  auto p = parts();
  for (auto& x : p) x.stamp().step(step);
  return p;
}

TEST(LearnedParts, TheFourthPartOfTheSessionAssemblesItAndOnlyEachAgentsOwnPartCounts) {
  agents_common::LearnedParts lp;
  lp.new_order(500);
  using K = agents_common::LearnedParts::Kind;
  // Of a session before the order: ignored, saying why.
  const auto stale = lp.add(parts_at(499)[0]);
  EXPECT_EQ(stale.kind, K::kIgnored);
  EXPECT_EQ(stale.why, "stamped at step 499, before the order of step 500");
  auto p = parts_at(620);
  // Part 2 from control.2's hot standby (or anyone but control.2): ignored.
  auto standby = p[1];
  standby.learned_by("control.2.standby");
  EXPECT_EQ(lp.add(standby).kind, K::kIgnored);
  EXPECT_EQ(lp.add(standby).why, "not control.2");
  auto bogus = p[1];
  bogus.part(7);
  EXPECT_EQ(lp.add(bogus).why, "part 7 of a controller of 4");
  for (int k = 0; k < 3; ++k) {
    const auto r = lp.add(p[static_cast<std::size_t>(k)]);
    EXPECT_EQ(r.kind, K::kWaiting);
    EXPECT_EQ(r.have, k + 1);
    EXPECT_FALSE(r.controller);
  }
  EXPECT_EQ(lp.add(p[1]).have, 3);  // the same part again counts once
  const auto done = lp.add(p[3]);
  ASSERT_EQ(done.kind, K::kComplete);
  EXPECT_EQ(done.from, "the 4 control agents, session 2");
  ASSERT_TRUE(done.controller);
  EXPECT_EQ(done.controller->weights, agents_common::assemble_parts(p).weights);
  EXPECT_EQ(lp.sessions_pending(), 0u);
  // A whole controller (part 0) is complete by itself.
  auto whole = agents_common::to_idl(*done.controller, 0);
  whole.stamp().step(700);
  whole.learned_by("marc-operator");
  const auto w = lp.add(whole);
  ASSERT_EQ(w.kind, K::kComplete);
  EXPECT_EQ(w.from, "marc-operator");
  EXPECT_EQ(w.controller->weights, done.controller->weights);
}

TEST(LearnedParts, PartsThatDisagreeAreRefusedAndANewOrderDropsWhatWasPending) {
  agents_common::LearnedParts lp;
  lp.new_order(10);
  using K = agents_common::LearnedParts::Kind;
  auto p = parts_at(100);
  p[2].mse_v(0.0124);  // control.3 saw another test
  for (int k = 0; k < 3; ++k) EXPECT_EQ(lp.add(p[static_cast<std::size_t>(k)]).kind, K::kWaiting);
  const auto r = lp.add(p[3]);
  EXPECT_EQ(r.kind, K::kRefused);
  EXPECT_NE(r.why.find("part 3 (control.3)"), std::string::npos) << r.why;
  EXPECT_FALSE(r.controller);
  EXPECT_EQ(lp.sessions_pending(), 0u);  // the refused session's parts went with it
  // Three parts of a session, then a new order: they are dropped, and that order's parts of step
  // 150 (its own) are counted afresh.
  auto q = parts_at(150);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(lp.add(q[static_cast<std::size_t>(k)]).kind, K::kWaiting);
  lp.new_order(150);
  EXPECT_EQ(lp.order_step(), 150u);
  EXPECT_EQ(lp.sessions_pending(), 0u);
  EXPECT_EQ(lp.add(q[3]).have, 1);
  // A malformed whole controller is refused, not thrown.
  auto bad = agents_common::to_idl(agents_common::assemble_parts(parts()), 0);
  bad.stamp().step(200);
  bad.weights(std::vector<double>(3, 0.0));
  EXPECT_EQ(lp.add(bad).kind, K::kRefused);
}

}  // namespace
}  // namespace marc
