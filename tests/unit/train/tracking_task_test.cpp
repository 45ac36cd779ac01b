// The trajectory-tracking task and the delay sweep in-process (issue 18 items 2-3,
// docs/thesis-results.md): each controller on the nominal rover against the failure criterion,
// a delay that makes Fbl-KP fail, the sweep's row structure and its determinism, the JSON, the
// option checks. The learned controller is the one of `marc train --seed 3` (trained once,
// ~9 s in RelWithDebInfo), as `marc scenario` and the sweep executable use by default.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "marc/plant/faults.hpp"
#include "marc/train/delay_sweep.hpp"
#include "marc/train/tracking_task.hpp"
#include "marc/train/train.hpp"
#include "support/trained.hpp"

namespace marc::train {
namespace {

const brains::Controller& default_controller() {
  static const brains::Controller c = test::trained_controller();
  return c;
}

TrackingTaskOptions nominal(std::uint64_t seed) {
  TrackingTaskOptions o;
  o.sim.seed = seed;
  return o;
}

void print(const char* who, const TrackingTaskResult& r) {
  std::printf(
      "%-16s %s: RMS (t >= 20 s) %.3f m, max %.3f m, max over the run %.3f m, final %.3f m, "
      "saturated steps %d, MSE v %.4f omega %.4f\n",
      who, r.passed ? "pass" : "FAIL", r.rms_error, r.max_error, r.max_error_all, r.final_error, r.saturated_steps,
      r.mse_v, r.mse_omega);
}

// Nominal rover, seed 500, figure eight, 60 s. The figures are those of the sweep's delay-0
// rows (docs/thesis-results.md, medians over seeds 500-519: 0.439 / 0.521 / 3.23 / 0.776 /
// 0.927 m).
TEST(TrackingTask, NominalRoverEachController) {
  const TrackingTaskOptions o = nominal(500);
  const TrackingTaskResult kp = run_tracking_task_kp(o);
  const TrackingTaskResult fbl = run_tracking_task_fbl(o);
  const TrackingTaskResult rl = run_tracking_task(default_controller(), o);
  const TrackingTaskResult fbl_nav = run_tracking_task(TrackingController::kFblSimpleNav, o, default_controller());
  const TrackingTaskResult rl_nav = run_tracking_task(TrackingController::kRlNav, o, default_controller());
  print("Fbl-KP", kp);
  print("Fbl-simple", fbl);
  print("Rl-default", rl);
  print("Fbl-simple/nav", fbl_nav);
  print("Rl-default/nav", rl_nav);
  for (const TrackingTaskResult* r : {&kp, &fbl, &rl, &fbl_nav, &rl_nav}) {
    EXPECT_TRUE(r->finite);
    EXPECT_EQ(r->steps, 6000);
  }
  // K&P on the estimate sits on its eps1 = 0.5 ring (docs/plant.md §8b: 0.43-0.45 m).
  EXPECT_TRUE(kp.passed);
  EXPECT_NEAR(kp.rms_error, 0.44, 0.03);
  EXPECT_LT(kp.max_error, 0.55);
  // The simple dynamic level on the same kinematic references: a little worse.
  EXPECT_TRUE(fbl.passed);
  EXPECT_GT(fbl.rms_error, kp.rms_error);
  EXPECT_NEAR(fbl.rms_error, 0.52, 0.04);
  // The learned controller does not follow the oscillator's references (its yaw-rate tracking
  // lags, the oscillator's gain 1/delta_d^2 = 4 turns that into large w_r, and the run loses
  // the reference in the second lobe): it fails the criterion on the nominal rover.
  EXPECT_FALSE(rl.passed);
  EXPECT_GT(rl.rms_error, 2.0);
  // With the navigator's proportional law (no feed-forward: a lag of ~v_d / K_X) both pass,
  // Rl close to the bound.
  EXPECT_TRUE(fbl_nav.passed);
  EXPECT_NEAR(fbl_nav.rms_error, 0.78, 0.05);
  EXPECT_TRUE(rl_nav.passed);
  EXPECT_NEAR(rl_nav.rms_error, 0.93, 0.05);
}

TEST(TrackingTask, CircleAndTheCriterionCanFail) {
  TrackingTaskOptions o = nominal(501);
  o.trajectory.shape = plant::TrajectoryShape::kCircle;
  o.trajectory.center_y = o.trajectory.size;  // starts at the origin heading east (R 5 m, 40 s)
  const TrackingTaskResult r = run_tracking_task_kp(o);
  print("Fbl-KP circle", r);
  EXPECT_TRUE(r.passed);
  EXPECT_LT(r.rms_error, 0.55);
  // The same run against a bound below its error fails (the criterion is applied).
  o.criterion.max_rms = 0.5 * r.rms_error;
  EXPECT_FALSE(run_tracking_task_kp(o).passed);
  o.criterion.max_rms = 1.0;
  o.criterion.max_error = 0.5 * r.max_error;
  EXPECT_FALSE(run_tracking_task_kp(o).passed);
}

// A delay the sweep shows fatal for K&P (docs/thesis-results.md: no seed of 500-519 passes
// from kKpFatalDelay T_s on).
constexpr int kKpFatalDelay = 41;

TEST(TrackingTask, LargeDelayMakesKpFail) {
  TrackingTaskOptions o = nominal(500);
  o.faults = plant::thesis_case_faults(plant::ThesisCase::kCase4, kKpFatalDelay, 500);
  const TrackingTaskResult r = run_tracking_task_kp(o);
  print("Fbl-KP delayed", r);
  EXPECT_FALSE(r.passed);
  EXPECT_TRUE(!r.finite || r.rms_error > 1.0 || r.max_error > 2.0);
}

// 2 seeds x 2 delays, both tasks, every controller: the rows (delay-major, then task, then
// controller), the thresholds, the same numbers on a second run, the JSON.
TEST(DelaySweep, RowStructureAndDeterminism) {
  DelaySweepOptions o;
  o.delays = {0, kKpFatalDelay};
  o.seeds = 2;
  o.first_seed = 500;
  o.rl = test::quick_controller();
  ASSERT_FALSE(o.rl.weights.empty());
  const DelaySweepResult a = run_delay_sweep(o);
  const DelaySweepResult b = run_delay_sweep(o);
  ASSERT_EQ(a.rows.size(), 14U);  // per delay: 5 tracking + 2 goal
  ASSERT_EQ(b.rows.size(), a.rows.size());
  EXPECT_EQ(a.runs, 28);
  const TrackingController tracking[] = {TrackingController::kFblKp, TrackingController::kFblSimple,
                                         TrackingController::kRl, TrackingController::kFblSimpleNav,
                                         TrackingController::kRlNav};
  for (std::size_t i = 0; i < a.rows.size(); ++i) {
    const DelaySweepRow& r = a.rows[i];
    const std::size_t j = i % 7;
    EXPECT_EQ(r.delay_steps, o.delays[i / 7]);
    EXPECT_EQ(r.task, j < 5 ? SweepTask::kTracking : SweepTask::kGoal);
    EXPECT_EQ(r.controller, j < 5 ? tracking[j] : (j == 5 ? TrackingController::kFblSimple : TrackingController::kRl));
    EXPECT_EQ(r.seeds, 2);
    ASSERT_EQ(r.seed_list.size(), 2U);
    EXPECT_EQ(r.seed_list[0], 500U);
    EXPECT_EQ(r.seed_list[1], 501U);
    ASSERT_EQ(r.metric.size(), 2U);
    ASSERT_EQ(r.pass.size(), 2U);
    EXPECT_EQ(r.passed, static_cast<int>(r.pass[0]) + static_cast<int>(r.pass[1]));
    EXPECT_DOUBLE_EQ(r.pass_fraction, r.passed / 2.0);
    EXPECT_EQ(r.median, std::min(r.metric[0], r.metric[1]));  // lower median of two
    // Deterministic: the same seeds give the same numbers.
    EXPECT_EQ(r.metric, b.rows[i].metric) << i;
    EXPECT_EQ(r.pass, b.rows[i].pass) << i;
    EXPECT_EQ(r.median_final_error, b.rows[i].median_final_error) << i;
  }
  // Nominal: K&P passes both seeds; at the fatal delay it passes none.
  EXPECT_EQ(a.rows[0].passed, 2);
  EXPECT_EQ(a.rows[7].passed, 0);
  // Goal task nominal: Fbl reaches the goal flag at about 21.3 s.
  EXPECT_EQ(a.rows[5].passed, 2);
  EXPECT_NEAR(a.rows[5].median, 21.3, 0.5);

  ASSERT_EQ(a.thresholds.size(), 7U);
  EXPECT_EQ(a.thresholds[0].controller, TrackingController::kFblKp);
  EXPECT_EQ(a.thresholds[0].first_below_half, kKpFatalDelay);
  EXPECT_EQ(a.thresholds[0].first_none, kKpFatalDelay);
  EXPECT_EQ(a.thresholds[0].thesis_fails_from, 4);
  EXPECT_EQ(a.thresholds[2].controller, TrackingController::kRl);
  EXPECT_EQ(a.thresholds[2].thesis_fails_from, 10);
  for (const DelayThreshold& t : a.thresholds) EXPECT_EQ(t.last_delay, kKpFatalDelay);

  const nlohmann::json j = nlohmann::json::parse(to_json(a, o));
  ASSERT_EQ(j["rows"].size(), 14U);
  EXPECT_EQ(j["rows"][0]["controller"], "Fbl-KP");
  EXPECT_EQ(j["rows"][0]["task"], "tracking");
  EXPECT_EQ(j["rows"][5]["task"], "goal");
  EXPECT_EQ(j["rows"][0]["seed_list"][1], 501);
  EXPECT_EQ(j["criterion"]["tracking"]["fail_if_rms_above_m"], 1.0);
  EXPECT_EQ(j["criterion"]["goal"]["fail_if_no_goal_flag_by_s"], 40.0);
  EXPECT_EQ(j["thresholds"].size(), 7U);
  EXPECT_EQ(j["runs"], 28);
}

TEST(DelaySweep, StopsWhenEveryControllerHasFailed) {
  DelaySweepOptions o;
  o.delays = {kKpFatalDelay, 0};
  o.seeds = 1;
  o.tasks = {SweepTask::kTracking};
  o.controllers = {TrackingController::kFblKp};
  o.stop_when_all_failed = true;
  const DelaySweepResult r = run_delay_sweep(o);
  ASSERT_EQ(r.rows.size(), 1U);
  EXPECT_EQ(r.thresholds[0].first_none, kKpFatalDelay);
}

TEST(DelaySweep, ThresholdsAreTheFirstDelaysBelowHalfAndWithNone) {
  std::vector<DelaySweepRow> rows(3);
  for (int k = 0; k < 3; ++k) {
    rows[static_cast<std::size_t>(k)].delay_steps = k;
    rows[static_cast<std::size_t>(k)].seeds = 4;
  }
  rows[0].passed = 4;
  rows[1].passed = 1;
  rows[2].passed = 0;
  const std::vector<DelayThreshold> t = delay_thresholds(rows);
  ASSERT_EQ(t.size(), 1U);
  EXPECT_EQ(t[0].first_below_half, 1);
  EXPECT_EQ(t[0].first_none, 2);
  EXPECT_EQ(t[0].last_delay, 2);
}

TEST(DelaySweep, RejectsBadOptions) {
  DelaySweepOptions o;
  o.delays = {plant::kMaxDelaySteps + 1};
  o.controllers = {TrackingController::kFblKp};
  EXPECT_THROW((void)run_delay_sweep(o), std::invalid_argument);
  o.delays = {0};
  o.seeds = 0;
  EXPECT_THROW((void)run_delay_sweep(o), std::invalid_argument);
  o.seeds = 1;
  o.controllers = {TrackingController::kRl};  // no weights
  EXPECT_THROW((void)run_delay_sweep(o), std::invalid_argument);
  EXPECT_EQ(parse_delay_list("3..5"), (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(parse_delay_list("0,9,10"), (std::vector<int>{0, 9, 10}));
  EXPECT_THROW((void)parse_delay_list("3-5"), std::invalid_argument);
  EXPECT_THROW((void)parse_delay_list("0..64"), std::invalid_argument);
  EXPECT_THROW((void)parse_delay_list(""), std::invalid_argument);
}

}  // namespace
}  // namespace marc::train
