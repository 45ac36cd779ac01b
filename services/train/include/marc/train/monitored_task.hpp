// A goal task under the monitor, with an in-process stand-in for the planner's sensor rules
// (SPEC §1 modes 2 and 3, the order of the DDS agents in lockstep): the monitor is fed every
// step (MonitorFeed, step 0 is never pushed); a window that flags a sensor module the estimator
// still uses disables the task (g3: the agents command u = 0), `reconfigure_delay` steps later
// the module is excluded (Simulation::exclude_sensor, R -> 1e12, latched), the monitor is told
// (Monitor::on_reconfigured with the whole excluded mask) and the task resumes (g2). An
// unmodelled fault (f_unc != 1) is only recorded here (the planner would order learning).
// For tests and measurements (allocates the window record).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "marc/brains/controller.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/train/goal_task.hpp"

namespace marc::train {

struct MonitoredTaskOptions {
  GoalTaskOptions task{};  ///< run length, faults, seed, stop_at_goal (the agents' rule)
  brains::MonitorConfig monitor{};
  /// Steps from the end of the flagging window to the exclusion (DDS lockstep: 2; 0: the
  /// estimator is reconfigured before the next step, the next window is clean).
  int reconfigure_delay = 2;
  bool exclude_sensors = true;  ///< false: never reconfigure (the planner is absent)
  bool notify_monitor = true;   ///< false: the monitor is not told about the exclusion
};

struct MonitoredWindow {
  std::int64_t step = 0;  ///< last step of the window
  double time = 0.0;      ///< [s]
  brains::FaultVector f;
  bool isolated = false;  ///< Monitor::last_isolated()
  /// The unmodelled network's features (MSE_v, MSE_omega mapped into [0, 1]).
  std::array<double, 2> unc_input{};
};

struct MonitoredTaskResult {
  GoalTaskResult task;
  std::vector<MonitoredWindow> windows;
  /// Step after which sensor module k was excluded (-1: never), plant::SensorModule order.
  std::array<std::int64_t, 6> excluded_at{-1, -1, -1, -1, -1, -1};
  /// Last step of the first window with f[n] != 1 (-1: never), fault-vector order.
  std::array<std::int64_t, brains::kNumMonitorNetworks> first_flag{-1, -1, -1, -1, -1, -1, -1};
  /// Windows up to `until_step` in which network n reports != 1, except `expected` (-1: none).
  [[nodiscard]] int alarms_except(int expected, std::int64_t until_step) const;
};

/// Learned controller (the agents' mean policies, as marc-control runs them).
[[nodiscard]] MonitoredTaskResult run_monitored_task(const brains::Controller& controller,
                                                     const MonitoredTaskOptions& opt);
/// The Fbl baseline.
[[nodiscard]] MonitoredTaskResult run_monitored_task_fbl(const MonitoredTaskOptions& opt);

}  // namespace marc::train
