// The planner's write-ahead of its decisions (marc/brains/write_ahead.hpp): what a decision
// changes of M_r, M_s and the mode record is in SQLite before any action is carried out, so a
// planner killed between the write-ahead and the send restarts with the decision.
#include "marc/brains/write_ahead.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "fresh_db.hpp"

namespace marc::brains {
namespace {

using test::fresh_db;

Controller controller(const std::string& id, double w) {
  Controller c;
  c.id = id;
  c.weights.assign(100, w);
  return c;
}

PlannerState running_with(const std::string& id) {
  PlannerState s;
  s.solutions = {{id, kNoFaults}};
  s.mode = PlannerMode::kRunning;
  s.active_controller = id;
  return s;
}

// Learning for f_unc from controller 1, and the record the store holds of it: order 7, sent at
// step 1200 with a 60 s budget, in launch `launch`.
std::pair<PlannerState, ModeRecord> learning_with_order(const std::string& launch) {
  PlannerState s = running_with("1");
  s.mode = PlannerMode::kLearning;
  s.current_faults = {1, 1, 1, 1, 1, 1, 2};
  ModeRecord saved = mode_record(s);
  saved.order_seq = 7;
  saved.order_step = 1200;
  saved.order_budget = 60.0;
  saved.launch = launch;
  return {s, saved};
}

bool has(const std::vector<Action>& actions, ActionKind k) {
  for (const auto& a : actions) {
    if (a.kind == k) return true;
  }
  return false;
}

// enc1 flagged while running: the exclusion (M_r) is written (the mode record stays: running
// controller 1); the "kill" comes before any action is carried out (the store is closed, nothing
// published), and the store reopened holds the exclusion.
TEST(WriteAhead, AnExclusionDecidedIsInTheStoreWhenThePlannerIsKilledBeforeItsSend) {
  const auto db = fresh_db("wal_excl");
  Planner p(running_with("1"));
  const ModeRecord saved = [&] {
    ModeRecord m = mode_record(p.state());
    m.launch = "L";
    return m;
  }();
  const auto actions = p.handle(FaultVectorEvent{{2, 1, 1, 1, 1, 1, 1}, 9, 576});
  ASSERT_TRUE(has(actions, ActionKind::kSetSensorR)) << p.last_reason();
  const WriteAhead w = write_ahead(actions, p.state(), saved, "L", false, std::nullopt);
  ASSERT_EQ(w.resources, &p.state().resources);
  EXPECT_TRUE(w.resources->excluded[0]);
  EXPECT_EQ(w.controller, nullptr);
  EXPECT_FALSE(w.mode.has_value()) << "an exclusion leaves the mode record as it is (still running controller 1)";
  {
    MemoryStore store(db);
    ASSERT_TRUE(commit(store, w).ok);
  }  // killed here: no action carried out
  MemoryStore again(db);
  EXPECT_TRUE(again.load_resources().excluded[0]);
  EXPECT_EQ(again.load_resources(), p.state().resources);
  EXPECT_FALSE(again.load_mode().has_value());
  // The same state once saved: nothing to write, nothing written.
  const WriteAhead none = write_ahead({}, p.state(), saved, "L", false, std::nullopt);
  EXPECT_TRUE(none.empty());
  EXPECT_TRUE(commit(again, none).ok);
}

// A learning session's result: the controller and the mode that runs it go in one transaction
// (a planner killed after it decided comes back running the learned controller, not the one
// before); the order fields of the finished session are cleared. A result whose id is not the
// one the decision stores is not written (its kStoreController then fails, logged).
TEST(WriteAhead, ALearnedControllerAndTheModeThatRunsItAreOneTransaction) {
  const auto db = fresh_db("wal_learned");
  const auto [s, saved] = learning_with_order("");
  Planner p(s);
  Controller c2 = controller("2", 0.25);
  const auto actions = p.handle(LearningResult{true, c2, "converged"});
  ASSERT_TRUE(has(actions, ActionKind::kStoreController)) << p.last_reason();
  const std::optional<Controller> learned = c2;
  const WriteAhead w = write_ahead(actions, p.state(), saved, "", false, learned);
  ASSERT_EQ(w.controller, &*learned);
  EXPECT_EQ(w.resources, nullptr);
  ASSERT_TRUE(w.mode.has_value());
  EXPECT_EQ(w.mode->mode, PlannerMode::kRunning);
  EXPECT_EQ(w.mode->active_controller, "2");
  EXPECT_EQ(w.mode->order_seq, 0u);
  {
    MemoryStore store(db);
    ASSERT_TRUE(commit(store, w).ok);
  }
  MemoryStore again(db);
  ASSERT_TRUE(again.get_controller("2").has_value());
  EXPECT_EQ(again.get_controller("2")->weights, c2.weights);
  EXPECT_EQ(again.load_mode()->active_controller, "2");

  const std::optional<Controller> other = controller("5", 0.5);
  EXPECT_EQ(write_ahead(actions, p.state(), saved, "", false, other).controller, nullptr);
}

// A new learning order is decided, not sent: its record carries no order until the order has
// gone out (order_seq 0), even when the saved record had one; a restarted planner resuming the
// stored order keeps its fields, and with nothing else changed writes nothing.
TEST(WriteAhead, ANewOrderIsWrittenWithoutItsFieldsAndAResumedOneKeepsThem) {
  const auto [s, saved] = learning_with_order("L");
  const std::vector<Action> order{{ActionKind::kStartLearning, "learn", "1"}};
  const WriteAhead fresh = write_ahead(order, s, saved, "L", false, std::nullopt);
  ASSERT_TRUE(fresh.mode.has_value());
  EXPECT_EQ(fresh.mode->order_seq, 0u);
  EXPECT_EQ(fresh.mode->order_step, 0u);
  EXPECT_EQ(fresh.mode->order_budget, 0.0);
  const WriteAhead resumed = write_ahead(order, s, saved, "L", true, std::nullopt);
  EXPECT_TRUE(resumed.empty());
  // In another launch the record is rewritten with it (and the order kept).
  const WriteAhead other_launch = write_ahead(order, s, saved, "M", true, std::nullopt);
  ASSERT_TRUE(other_launch.mode.has_value());
  EXPECT_EQ(other_launch.mode->launch, "M");
  EXPECT_EQ(other_launch.mode->order_seq, 7u);
}

}  // namespace
}  // namespace marc::brains
