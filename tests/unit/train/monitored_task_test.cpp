// The monitor on the plant with the planner's sensor rule in the loop (run_monitored_task: a
// flagged sensor stops the agents, 2 steps later the estimator excludes it, the monitor is told
// through Monitor::on_reconfigured, the task resumes — the DDS lockstep order), 40 s per run:
//   case 1   no alarm (learned controller, Fbl);
//   case 2   encoder 1 off at step 500: flagged within 2 windows, no other alarm through 40 s
//            (approach, stopping and standing at the goal). Before the isolation rule
//            (docs/brains.md §6) the learned controller's runs raised f_unc while stopping
//            (the fault window's tracking errors had been learned into the default category)
//            and Fbl's in the fault window itself;
//   case 3c  no torque on the right side: still flagged by the unmodelled network.
// The learned controller is `marc train --seed 3` (the defaults), tests/support/trained.hpp's.
#include "marc/train/monitored_task.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "marc/train/train.hpp"
#include "support/trained.hpp"

namespace marc::train {
namespace {

constexpr int kSeeds = 20;
constexpr int kSteps = 4000;  // 40 s
constexpr std::int64_t kFaultStep = 500;
constexpr std::int64_t kWindow = static_cast<std::int64_t>(brains::kMonitorWindow);
constexpr int kEnc1 = static_cast<int>(brains::MonitorNetwork::kEnc1);
constexpr int kUnc = static_cast<int>(brains::MonitorNetwork::kUnc);

// `marc train --seed 3` (the defaults): tests/support/trained.hpp's, trained once per build.
const brains::Controller& learned_controller() {
  static const brains::Controller c = test::trained_controller();
  return c;
}

MonitoredTaskOptions options(plant::ThesisCase c, std::uint64_t seed, bool learned) {
  MonitoredTaskOptions o;
  o.task.sim.seed = seed;
  o.task.steps = kSteps;
  o.task.stop_at_goal = learned;  // marc-control commands 0 at the goal flag, marc-fbl does not
  o.task.faults = plant::thesis_case_faults(c);
  return o;
}

template <class Run>
void expect_case_one(const char* who, Run&& run) {
  int alarms = 0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const MonitoredTaskResult r = run(options(plant::ThesisCase::kCase1, seed, true));
    EXPECT_EQ(r.windows.size(), static_cast<std::size_t>(kSteps / kWindow));
    const int a = r.alarms_except(-1, kSteps);
    EXPECT_EQ(a, 0) << who << " case 1 seed " << seed;
    alarms += a;
  }
  std::printf("[monitored] %s case 1: %d alarm windows, %d seeds x 40 s\n", who, alarms, kSeeds);
}

template <class Run>
void expect_case_two(const char* who, bool learned, Run&& run) {
  int other = 0;
  int worst_delay = 0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const MonitoredTaskResult r = run(options(plant::ThesisCase::kCase2, seed, learned));
    const std::int64_t flag = r.first_flag[kEnc1];
    ASSERT_GT(flag, kFaultStep) << who << " seed " << seed;
    EXPECT_LE(flag - kFaultStep, 2 * kWindow) << who << " seed " << seed;
    EXPECT_EQ(r.excluded_at[0], flag + 2) << who << " seed " << seed;
    for (std::size_t m = 1; m < 6; ++m) EXPECT_EQ(r.excluded_at[m], -1) << who << " " << m;
    worst_delay = std::max(worst_delay, static_cast<int>(flag - kFaultStep));
    const int a = r.alarms_except(kEnc1, kSteps);
    EXPECT_EQ(a, 0) << who << " case 2 seed " << seed << ": first f_unc != 1 at step " << r.first_flag[kUnc];
    other += a;
    // Isolated: the flagging window and the one in which the estimator was reconfigured.
    int isolated = 0;
    for (const MonitoredWindow& w : r.windows) isolated += w.isolated ? 1 : 0;
    EXPECT_EQ(isolated, 2) << who << " seed " << seed;
    if (learned) {
      EXPECT_TRUE(r.task.goal_reached) << seed;
      EXPECT_LT(r.task.final_error, 1.0) << seed;
    }
  }
  std::printf(
      "[monitored] %s case 2: enc1 flagged in %d / %d runs, worst delay %d steps, "
      "%d other alarm windows through 40 s\n",
      who, kSeeds, kSeeds, worst_delay, other);
}

TEST(MonitoredTask, FblCaseOneRaisesNoAlarm) {
  expect_case_one("Fbl", [](MonitoredTaskOptions o) {
    o.task.stop_at_goal = false;
    return run_monitored_task_fbl(o);
  });
}

TEST(MonitoredTask, FblCaseTwoFlagsEncoderOneAndNothingElse) {
  expect_case_two("Fbl", false, [](const MonitoredTaskOptions& o) { return run_monitored_task_fbl(o); });
}

// What the isolation prevents with Fbl: the fault window's tracking errors (the dead encoder
// still fused: v, omega estimates wrong) are outside the default category's vigilance box in
// most runs, i.e. f_unc = 2 beside f_enc1 = 2 and the planner would have ordered learning.
TEST(MonitoredTask, FblFaultWindowWouldFailTheUnmodelledVigilance) {
  const double rho = brains::MonitorConfig{}.unmodelled_art.rho;
  int outside = 0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const MonitoredTaskResult r = run_monitored_task_fbl(options(plant::ThesisCase::kCase2, seed, false));
    std::array<double, 2> lo{1.0, 1.0};
    std::array<double, 2> hi{0.0, 0.0};
    for (const MonitoredWindow& w : r.windows) {
      for (std::size_t d = 0; d < 2; ++d) {
        lo[d] = std::min(lo[d], w.unc_input[d]);
        hi[d] = std::max(hi[d], w.unc_input[d]);
      }
      if (!w.isolated) continue;
      // Category 1 (beta = 1, one category so far) is the box of the windows before this one.
      const double width = (hi[0] - lo[0]) + (hi[1] - lo[1]);
      if (1.0 - 0.5 * width < rho) ++outside;
      break;
    }
  }
  std::printf("[monitored] Fbl case 2: fault window outside the f_unc default box in %d / %d\n", outside, kSeeds);
  EXPECT_GE(outside, kSeeds / 2);
}

// Without the reconfiguration notice the monitor cannot know the estimate is clean again: the
// unmodelled network stays isolated (no false alarm, but no unmodelled detection either).
TEST(MonitoredTask, WithoutTheNoticeTheUnmodelledNetworkStaysIsolated) {
  MonitoredTaskOptions o = options(plant::ThesisCase::kCase2, 1, false);
  o.notify_monitor = false;
  const MonitoredTaskResult r = run_monitored_task_fbl(o);
  ASSERT_GT(r.first_flag[kEnc1], 0);
  for (const MonitoredWindow& w : r.windows) {
    EXPECT_EQ(w.isolated, w.step >= r.first_flag[kEnc1]) << w.step;
    EXPECT_EQ(w.f.f[kUnc], 1) << w.step;
  }
}

TEST(MonitoredTask, LearnedControllerCasesOneTwoAndThreeC) {
  const brains::Controller& trained = learned_controller();
  const auto run = [&](const MonitoredTaskOptions& o) { return run_monitored_task(trained, o); };
  expect_case_one("learned", run);
  expect_case_two("learned", true, run);

  // The DDS run of the report (seed 1): enc1 flagged in window 8 (step 576), excluded at 578,
  // and window 32 (steps 2049..2112, stopping before the goal flag) no longer raises f_unc.
  const MonitoredTaskResult one = run(options(plant::ThesisCase::kCase2, 1, true));
  EXPECT_EQ(one.first_flag[kEnc1], 576);
  EXPECT_EQ(one.excluded_at[0], 578);
  ASSERT_GT(one.windows.size(), 32u);
  EXPECT_EQ(one.windows[32].step, 2112);
  EXPECT_EQ(one.windows[32].f.f[kUnc], 1);

  int flagged = 0;
  double t_min = 1e9;
  double t_max = 0.0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const MonitoredTaskResult r = run(options(plant::ThesisCase::kCase3c, seed, true));
    EXPECT_EQ(r.alarms_except(kUnc, kSteps), 0) << "case 3c seed " << seed;
    if (r.first_flag[kUnc] < 0) continue;
    EXPECT_GT(r.first_flag[kUnc], kFaultStep);
    ++flagged;
    t_min = std::min(t_min, 0.01 * static_cast<double>(r.first_flag[kUnc]));
    t_max = std::max(t_max, 0.01 * static_cast<double>(r.first_flag[kUnc]));
  }
  std::printf("[monitored] learned case 3c: f_unc raised in %d / %d runs, first at %.2f .. %.2f s\n", flagged, kSeeds,
              t_min, t_max);
  EXPECT_EQ(flagged, kSeeds);
}

// The unmodelled network's readings (MonitorConfig::calmer_is_default, unmodelled_from_zero) over
// every thesis case with the learned controller, 20 seeds each, lockstep in-process. The shipped
// reading (calmer is default) must keep every verdict the thesis asks for: no f_unc in cases 1
// and 2, f_unc after the fault in every run of 3c. Prints, per case and reading, the runs with
// f_unc raised and the first flag's range.
TEST(MonitoredTask, TheShippedUnmodelledReadingKeepsEveryThesisVerdict) {
  const brains::Controller& trained = learned_controller();
  struct Case {
    plant::ThesisCase c;
    const char* name;
  };
  const Case cases[] = {{plant::ThesisCase::kCase1, "1"},
                        {plant::ThesisCase::kCase2, "2"},
                        {plant::ThesisCase::kCase3a, "3a"},
                        {plant::ThesisCase::kCase3bFlFr, "3b-flfr"},
                        {plant::ThesisCase::kCase3bFlRr, "3b-flrr"},
                        {plant::ThesisCase::kCase3c, "3c"},
                        {plant::ThesisCase::kCase4, "4"}};
  const char* readings[3] = {"thesis", "calmer is default", "from zero"};
  for (const Case& c : cases) {
    std::array<int, 3> flagged{0, 0, 0};
    std::array<double, 3> t_min{1e9, 1e9, 1e9}, t_max{0, 0, 0};
    for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
      for (int k = 0; k < 3; ++k) {
        MonitoredTaskOptions o = options(c.c, seed, true);
        o.monitor.calmer_is_default = k == 1;
        o.monitor.unmodelled_from_zero = k == 2;
        const MonitoredTaskResult r = run_monitored_task(trained, o);
        const std::int64_t first = r.first_flag[kUnc];
        if (k == 1 && c.c == plant::ThesisCase::kCase3c) {
          EXPECT_GT(first, kFaultStep) << "3c seed " << seed;
        }
        if (first < 0) continue;
        ++flagged[k];
        t_min[k] = std::min(t_min[k], 0.01 * static_cast<double>(first));
        t_max[k] = std::max(t_max[k], 0.01 * static_cast<double>(first));
      }
    }
    for (int k = 0; k < 3; ++k) {
      std::printf("[monitored] learned case %-7s %-17s f_unc raised in %2d / %d runs", c.name, readings[k], flagged[k],
                  kSeeds);
      if (flagged[k] > 0) std::printf(", first at %.2f .. %.2f s", t_min[k], t_max[k]);
      std::printf("\n");
    }
    if (c.c == plant::ThesisCase::kCase1 || c.c == plant::ThesisCase::kCase2) {
      EXPECT_EQ(flagged[1], 0) << c.name;
    }
    if (c.c == plant::ThesisCase::kCase3c) {
      EXPECT_EQ(flagged[1], kSeeds);
    }
  }
}

}  // namespace
}  // namespace marc::train
