// marc::apps::Navigator — the reference generator, kinematic tracking law and task state (goals, learning sessions) as
// a service. The process (services/apps/navigator/navigator_main.cpp) is options -> Navigator -> run(); a test runs one
// in-process on any bus (the memory backend too) and calls pass() itself.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "marc/brains/online_learning.hpp"
#include "marc/service/runtime.hpp"

namespace marc::apps {

class Navigator {
 public:
  Navigator(service::Context& ctx, std::optional<mission::Goal> initial, const brains::OnlineLearningParams& learn,
            const std::string& state_path);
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
