// The monitor (brains::Monitor, default parameters) on the real plant's streams: fault-free
// case-1 runs driven by Fbl raise no alarm over 20 seeds, a sensor module switched off (thesis
// case 2 for the encoders) is flagged by the end of the first full window after the fault and
// stays flagged, and no other sensor network is disturbed. (The learned controller's runs are
// checked in train_test.cpp, which trains one.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "marc/train/goal_task.hpp"
#include "marc/train/monitor_input.hpp"

namespace marc::train {
namespace {

TEST(MonitorOnPlant, FblFaultFreeRunsRaiseNoAlarmOverTwentySeeds) {
  int alarms = 0;
  int windows = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    brains::Monitor monitor;
    MonitorFeed feed;
    GoalTaskOptions opt;
    opt.sim.seed = seed;
    const GoalTaskResult r = run_goal_task_fbl(opt, [&](const plant::StepOutput& out) {
      if (!feed.push(monitor, out)) return;
      ++windows;
      if (!monitor.last().all_default()) {
        ++alarms;
        ADD_FAILURE() << "seed " << seed << " step " << out.step << ": fault vector " << monitor.last().f[0]
                      << monitor.last().f[1] << monitor.last().f[2] << monitor.last().f[3] << monitor.last().f[4]
                      << monitor.last().f[5] << monitor.last().f[6];
      }
    });
    EXPECT_TRUE(r.goal_reached) << seed;
  }
  std::printf("[monitor] Fbl case 1: %d alarm windows of %d (20 seeds x 60 s)\n", alarms, windows);
  EXPECT_EQ(windows, 20 * 93);
  EXPECT_EQ(alarms, 0);
}

struct DeadModule {
  const char* name;
  plant::FaultTarget target;
  brains::MonitorNetwork network;
};

void PrintTo(const DeadModule& m, std::ostream* os) { *os << m.name; }

class ModuleOffOnPlant : public ::testing::TestWithParam<DeadModule> {};

TEST_P(ModuleOffOnPlant, FlaggedWithinOneWindowAndStaysFlagged) {
  const DeadModule& c = GetParam();
  constexpr std::int64_t kWindow = static_cast<std::int64_t>(brains::kMonitorWindow);
  int worst_delay = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    for (std::int64_t start : {500, 777}) {  // case 2 (step 500) and a switch mid-window
      brains::Monitor monitor;
      MonitorFeed feed;
      GoalTaskOptions opt;
      opt.sim.seed = seed;
      opt.steps = 1400;
      opt.faults.push_back({plant::FaultKind::kSensorOff, c.target, 0.0, start, 0, 0});
      std::int64_t detected = -1;
      int flagged_after = 0;
      int windows_after = 0;
      (void)run_goal_task_fbl(opt, [&](const plant::StepOutput& out) {
        if (!feed.push(monitor, out)) return;
        const brains::FaultVector& f = monitor.last();
        // The fault acts on the sample of step start + 1 (sensors sample after the step).
        const bool after = out.step > start;
        for (std::size_t n = 0; n < 6; ++n) {
          if (static_cast<brains::MonitorNetwork>(n) == c.network) continue;
          EXPECT_EQ(f.f[n], 1) << c.name << " seed " << seed << " network " << n;
        }
        if (!after) {
          EXPECT_TRUE(f.all_default()) << c.name << " before the fault, seed " << seed;
          return;
        }
        if (detected < 0 && f[c.network] != 1) detected = out.step;
        if (detected >= 0) {
          ++windows_after;
          flagged_after += f[c.network] != 1 ? 1 : 0;
        }
      });
      ASSERT_GE(detected, 0) << c.name << " not flagged, seed " << seed << " start " << start;
      // End of the window that contains the fault, or of the next one.
      const std::int64_t fault_window_end = (start / kWindow + 1) * kWindow;
      EXPECT_LE(detected, fault_window_end + kWindow) << c.name << " seed " << seed;
      EXPECT_EQ(flagged_after, windows_after) << c.name << ": back to 1 while dead";
      worst_delay = std::max(worst_delay, static_cast<int>(detected - start));
    }
  }
  std::printf("[monitor] %s off: flagged in every run, worst delay %d steps\n", c.name, worst_delay);
}

INSTANTIATE_TEST_SUITE_P(Plant, ModuleOffOnPlant,
                         ::testing::Values(DeadModule{"enc1", plant::FaultTarget::kEnc1, brains::MonitorNetwork::kEnc1},
                                           DeadModule{"enc2", plant::FaultTarget::kEnc2, brains::MonitorNetwork::kEnc2},
                                           DeadModule{"enc3", plant::FaultTarget::kEnc3, brains::MonitorNetwork::kEnc3},
                                           DeadModule{"enc4", plant::FaultTarget::kEnc4, brains::MonitorNetwork::kEnc4},
                                           DeadModule{"gps", plant::FaultTarget::kGps, brains::MonitorNetwork::kGps},
                                           DeadModule{"ins", plant::FaultTarget::kIns, brains::MonitorNetwork::kIns}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

// A side without torque (thesis case 3c) driven by Fbl, in the thesis's reading of the unmodelled
// network (calmer_is_default off): f_unc leaves 1 after the fault. With Fbl the fault's speed
// errors grow over ~10 windows (a_v 0.02 -> 0.67) and the default box grows with them inside the
// vigilance, so what is flagged is a later window with less error than the box (2026-12-18, seeds
// 1-20: 12 of 20 runs flagged, 7.7-48 s; with calmer_is_default, the shipped reading, 1 of 20).
// The learned controller's 3c runs, the system's, are flagged in both readings (20 of 20,
// monitored_task_test.cpp).
TEST(MonitorOnPlant, NoTorqueOnOneSideRaisesTheUnmodelledFault) {
  brains::MonitorConfig thesis;
  thesis.calmer_is_default = false;
  brains::Monitor monitor(thesis);
  MonitorFeed feed;
  GoalTaskOptions opt;
  opt.sim.seed = 2;
  opt.faults = plant::thesis_case_faults(plant::ThesisCase::kCase3c);
  double t_flag = -1.0;
  (void)run_goal_task_fbl(opt, [&](const plant::StepOutput& out) {
    if (feed.push(monitor, out) && t_flag < 0 && monitor.last()[brains::MonitorNetwork::kUnc] != 1) {
      t_flag = out.time;
    }
  });
  std::printf("[monitor] case 3c with Fbl: f_unc != 1 first at %.2f s\n", t_flag);
  EXPECT_GT(t_flag, 5.0);  // not before the fault (step 500)
}

}  // namespace
}  // namespace marc::train
