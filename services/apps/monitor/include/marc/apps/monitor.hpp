// marc::apps::Monitor — the monitor agent (wavelet features + FuzzyART networks -> fault vector) as a service.
// The process (services/apps/monitor/monitor_main.cpp) is options -> Monitor -> run(); a test runs
// one in-process on any bus (the memory backend too) and calls pass() itself.
#pragma once

#include <memory>
#include <string>

#include "marc/brains/monitor.hpp"
#include "marc/service/runtime.hpp"

namespace marc::apps {

class Monitor {
 public:
  Monitor(service::Context& ctx, std::string state, const brains::MonitorConfig& config);
  ~Monitor();
  Monitor(const Monitor&) = delete;
  Monitor& operator=(const Monitor&) = delete;
  // Until ctx.stopping(); the process's exit code.
  int run();
  // One pass: what came on every reader, then what is due (the constructor restored the
  // state file: a test drives a restarted monitor with pass() alone). The caller holds a
  // service::Drive::Pass of ctx.drive (run() does).
  void pass();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::apps
