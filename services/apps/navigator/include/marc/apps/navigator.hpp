// marc::apps::Navigator — the reference generator, kinematic tracking law and task state (goals, learning sessions) as
// a service. The process (services/apps/navigator/navigator_main.cpp) is options -> Navigator -> run(); a test runs one
// in-process on any bus (the memory backend too) and calls pass() itself.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "marc/brains/online_learning.hpp"
#include "marc/plant/tracking.hpp"
#include "marc/service/runtime.hpp"

namespace marc::apps {

// The process's task options, checked: --goal X Y with --tolerance (as goal id 1; empty: none),
// --track TEXT (plant::parse_track; empty: none). Throw bus::ConfigError naming the option.
std::optional<mission::Goal> goal_option(const std::vector<double>& xy, double tolerance);
std::optional<plant::TrackTask> track_option(const std::string& text);

class Navigator {
 public:
  // `track`: the trajectory-tracking task (issue 18) instead of a goal: from the first estimate
  // the reference is plant::navigator_law toward the trajectory's centre-of-mass reference at the
  // estimate's sim time; at track->duration the task ends (goal_reached, the rover stops). Goals
  // that arrive meanwhile are logged and ignored.
  Navigator(service::Context& ctx, std::optional<mission::Goal> initial, const brains::OnlineLearningParams& learn,
            const std::string& state_path, std::optional<plant::TrackTask> track = std::nullopt);
  ~Navigator();
  Navigator(const Navigator&) = delete;
  Navigator& operator=(const Navigator&) = delete;
  // Until ctx.stopping(); the process's exit code.
  int run();
  // One pass: what came on every reader, then what is due. The caller holds a
  // service::Drive::Pass of ctx.drive (run() does).
  void pass();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::apps
