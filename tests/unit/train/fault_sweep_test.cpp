// Which faults need a new controller (issue 19 item 1, marc/train/fault_sweep.hpp; the
// candidates themselves: Faults.NamedFaults… in the plant's tests): on the default controller of `marc train --seed
// 3` the left side at 40 % torque degrades the controller test on the faulted rover by more than
// 2x while the goal is still reached (a fault for relearning), a whole-rover delay of 63 T_s
// too; the same options give the same rows; the offline relearning fills its columns.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "marc/train/controller_check.hpp"
#include "marc/train/fault_sweep.hpp"
#include "marc/train/train.hpp"
#include "support/trained.hpp"

namespace marc::train {
namespace {

TEST(FaultSweep, TheLeftSideAt40PercentDegradesTheDefaultControllerButStaysControllable) {
  FaultSweepOptions o;
  o.rl = test::trained_controller();
  o.seeds = 2;
  o.faults = {plant::named_fault("nominal"), plant::named_fault("left-gain-40"), plant::named_fault("fl-stuck")};
  const FaultSweepResult a = run_fault_sweep(o);
  const FaultSweepResult b = run_fault_sweep(o);
  ASSERT_EQ(a.rows.size(), 3U);
  EXPECT_EQ(a.runs, 3 * 2 * 3);
  const FaultSweepRow& nominal = a.rows[0];
  const FaultSweepRow& left = a.rows[1];
  EXPECT_EQ(nominal.rl_reached, 2);
  EXPECT_EQ(nominal.fbl_reached, 2);
  EXPECT_NEAR(nominal.rl_t_goal, 22.1, 0.5);  // case 1's arrival (docs/thesis-results.md)
  EXPECT_DOUBLE_EQ(nominal.test_ratio_v, 1.0);
  EXPECT_FALSE(nominal.needs_new_controller);
  // Measured (2026-12-25, seeds 500..503): test MSE v 0.038 -> 0.51 (13.5x), omega 2.0x; the goal
  // still reached at 21.9 s.
  EXPECT_EQ(left.rl_reached, 2);
  EXPECT_GT(left.test_ratio_v, 4.0);
  EXPECT_GT(left.test_mse_v, nominal.test_mse_v);
  EXPECT_TRUE(left.needs_new_controller);
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    EXPECT_EQ(a.rows[i].test_mse_v, b.rows[i].test_mse_v) << i;
    EXPECT_EQ(a.rows[i].rl_t_goal, b.rows[i].rl_t_goal) << i;
    EXPECT_EQ(a.rows[i].fbl_final_error, b.rows[i].fbl_final_error) << i;
    EXPECT_EQ(a.rows[i].relearn_episodes, 0) << i;
  }
  const nlohmann::json j = nlohmann::json::parse(to_json(a, o));
  ASSERT_EQ(j["rows"].size(), 3U);
  EXPECT_EQ(j["rows"][1]["fault"], "left-gain-40");
  EXPECT_EQ(j["rows"][1]["needs_new_controller"], true);
  EXPECT_EQ(j["options"]["seeds"], 2);
}

TEST(FaultSweep, TheControllerTestOnAFaultedRoverIsWorseAndAFaultThePlantRefusesIsNamed) {
  const brains::Controller& c = test::quick_controller();
  ControllerCheckOptions o;
  o.episodes = 1;
  const ControllerCheck nominal = check_controller(c, o);
  o.faults = plant::named_fault("left-gain-20", 0).faults;
  const ControllerCheck faulted = check_controller(c, o);
  EXPECT_GT(nominal.steps, 0);
  EXPECT_GT(faulted.steps, 0);
  EXPECT_NE(faulted.mse_v, nominal.mse_v);
  o.faults.front().magnitude = 1.5;  // a gain outside [0, 1]
  const ControllerCheck refused = check_controller(c, o);
  EXPECT_FALSE(refused.passed);
  EXPECT_EQ(refused.steps, 0);
  EXPECT_FALSE(refused.message.empty());

  FaultSweepOptions s;
  s.rl = c;
  s.seeds = 1;
  s.faults = {plant::named_fault("nominal"), plant::named_fault("left-gain-20")};
  s.faults.back().name = "bad";
  s.faults.back().faults.front().magnitude = 1.5;
  try {
    (void)run_fault_sweep(s);
    FAIL() << "a refused fault was swept";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fault 'bad'"), std::string::npos) << e.what();
  }
  s.faults.pop_back();
  s.seeds = 0;
  EXPECT_THROW((void)run_fault_sweep(s), std::invalid_argument);
  s.seeds = 1;
  s.rl = {};
  EXPECT_THROW((void)run_fault_sweep(s), std::invalid_argument);
}

TEST(FaultSweep, RelearningOfflineFillsItsColumnsForEveryFaultButTheReference) {
  FaultSweepOptions o;
  o.rl = test::quick_controller();
  o.seeds = 1;
  o.relearn = true;
  o.relearn_max_episodes = 5;
  o.faults = {plant::named_fault("nominal"), plant::named_fault("fl-gain-40")};
  const FaultSweepResult r = run_fault_sweep(o);
  ASSERT_EQ(r.rows.size(), 2U);
  EXPECT_EQ(r.rows[0].relearn_episodes, 0);  // the reference row is not relearned
  EXPECT_EQ(r.rows[1].relearn_episodes, 5);
  EXPECT_FALSE(r.rows[1].relearn_converged);
  EXPECT_TRUE(std::isfinite(r.rows[1].relearned_test_mse_v));
  EXPECT_GT(r.rows[1].relearned_test_mse_v, 0.0);
  EXPECT_DOUBLE_EQ(r.rows[1].relearned_ratio_v, r.rows[1].relearned_test_mse_v / r.rows[1].test_mse_v);

  // The episodic search, once per seed: its relearnings' test episodes are counted, and what it
  // keeps scores no worse than the start on its own batch.
  o.relearn_method = RelearnMethod::kEpisodic;
  o.relearn_each_seed = true;
  o.seeds = 2;
  o.episodic.candidates = 4;
  o.episodic.batch = 1;
  o.episodic.check.episodes = 1;
  const FaultSweepResult e = run_fault_sweep(o);
  ASSERT_EQ(e.rows.size(), 2U);
  EXPECT_EQ(e.rows[1].relearn_episodes, 2 * (1 + 4));  // per seed: the start and 4 candidates, 1 episode each
  EXPECT_TRUE(std::isfinite(e.rows[1].relearned_test_mse_v));
  EXPECT_LE(e.rows[1].relearned_halved, 2);
  ASSERT_EQ(e.rows[1].relearned_test_per_seed.size(), 2U);
  ASSERT_EQ(e.rows[1].default_test_per_seed.size(), 2U);
  int halved = 0;
  for (std::size_t i = 0; i < 2; ++i) {
    halved += e.rows[1].relearned_test_per_seed[i] <= 0.5 * e.rows[1].default_test_per_seed[i] ? 1 : 0;
  }
  EXPECT_EQ(halved, e.rows[1].relearned_halved);
  const nlohmann::json j = nlohmann::json::parse(to_json(e, o));
  EXPECT_EQ(j["rows"][1]["relearn"]["relearned_test_mse_per_seed"].size(), 2U);
  EpisodicRelearnOptions x;
  x.candidates = 6;
  x.batch = 1;
  x.check.episodes = 1;
  x.faults = plant::named_fault("fl-gain-40", 0).faults;
  const EpisodicRelearn er = relearn_episodic(o.rl, x);
  EXPECT_LE(er.best_score, er.start_score);
  EXPECT_EQ(er.candidates, 6);
  EXPECT_EQ(er.episodes, 7);
  EXPECT_EQ(er.controller.weights == o.rl.weights, er.kept == 0);
  EXPECT_EQ(er.controller.provenance.parent_id, o.rl.id);
}

// TrainOptions::initial: learning goes on from those weights (one episode moves them a little),
// not from the learner's random ones, and the result names its parent.
TEST(FaultSweep, TrainingFromAControllerGoesOnFromItsWeights) {
  const brains::Controller& start = test::quick_controller();
  TrainOptions t;
  t.seed = 4;
  t.max_episodes = 1;
  t.evaluate_case1 = false;
  t.write_png = false;
  const brains::Controller scratch = train(t).controller;
  t.initial = start;
  const brains::Controller warm = train(t).controller;
  ASSERT_EQ(warm.weights.size(), start.weights.size());
  ASSERT_EQ(scratch.weights.size(), start.weights.size());
  double d_warm = 0.0;
  double d_scratch = 0.0;
  for (std::size_t i = 0; i < start.weights.size(); ++i) {
    d_warm += std::abs(warm.weights[i] - start.weights[i]);
    d_scratch += std::abs(scratch.weights[i] - start.weights[i]);
  }
  EXPECT_LT(d_warm, 0.25 * d_scratch) << "warm " << d_warm << ", scratch " << d_scratch;
  EXPECT_EQ(warm.provenance.parent_id, start.id);
  EXPECT_TRUE(scratch.provenance.parent_id.empty());
}

}  // namespace
}  // namespace marc::train
