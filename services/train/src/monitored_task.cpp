#include "marc/train/monitored_task.hpp"

#include "marc/train/monitor_input.hpp"

namespace marc::train {

int MonitoredTaskResult::alarms_except(int expected, std::int64_t until_step) const {
  int n = 0;
  for (const MonitoredWindow& w : windows) {
    if (w.step > until_step) break;
    for (std::size_t k = 0; k < brains::kNumMonitorNetworks; ++k) {
      if (static_cast<int>(k) != expected && w.f.f[k] != 1) {
        ++n;
        break;
      }
    }
  }
  return n;
}

namespace {

template <class Run>
MonitoredTaskResult run_monitored(const MonitoredTaskOptions& opt, Run&& run) {
  MonitoredTaskResult r;
  brains::Monitor monitor(opt.monitor);
  MonitorFeed feed;
  std::uint8_t excluded = 0;
  std::uint8_t pending = 0;  // flagged, not yet excluded
  int countdown = -1;        // steps until the exclusion (-1: none pending)
  const StepObserver observe = [&](const plant::StepOutput& out) {
    if (!feed.push(monitor, out)) return;
    const brains::FaultVector& f = monitor.last();
    const auto in = monitor.last_input(brains::MonitorNetwork::kUnc);
    r.windows.push_back({out.step, out.time, f, monitor.last_isolated(), {in[0], in[1]}});
    for (std::size_t k = 0; k < brains::kNumMonitorNetworks; ++k) {
      if (f.f[k] != 1 && r.first_flag[k] < 0) r.first_flag[k] = out.step;
    }
    if (!opt.exclude_sensors) return;
    for (std::size_t k = 0; k < 6; ++k) {
      const auto bit = static_cast<std::uint8_t>(1u << k);
      if (f.f[k] != 1 && (excluded & bit) == 0) pending |= bit;
    }
    if (pending != 0 && countdown < 0) countdown = opt.reconfigure_delay;
  };
  const TaskSupervisor supervise = [&](plant::Simulation& sim, const plant::StepOutput& out) {
    if (countdown < 0) return false;
    if (countdown > 0) {
      --countdown;
      return true;  // g3: stopped until the estimator is reconfigured
    }
    for (std::size_t k = 0; k < 6; ++k) {
      if ((pending & (1u << k)) == 0) continue;
      (void)sim.exclude_sensor(static_cast<plant::SensorModule>(k));
      r.excluded_at[k] = out.step;
    }
    excluded |= pending;
    pending = 0;
    countdown = -1;
    if (opt.notify_monitor) monitor.on_reconfigured(excluded);
    return false;  // g2: resume
  };
  r.task = run(observe, supervise);
  return r;
}

}  // namespace

MonitoredTaskResult run_monitored_task(const brains::Controller& controller, const MonitoredTaskOptions& opt) {
  return run_monitored(
      opt, [&](const StepObserver& o, const TaskSupervisor& s) { return run_goal_task(controller, opt.task, o, s); });
}

MonitoredTaskResult run_monitored_task_fbl(const MonitoredTaskOptions& opt) {
  return run_monitored(
      opt, [&](const StepObserver& o, const TaskSupervisor& s) { return run_goal_task_fbl(opt.task, o, s); });
}

}  // namespace marc::train
