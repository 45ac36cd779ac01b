// A service process that does not stop when told to, for the stop deadline's tests
// (StopDeadline.*): `--stuck loop` ignores the stop request; `--stuck teardown` returns from its
// body and then hangs at exit (as a vendor's teardown that deadlocks would); `--stuck no`
// stops as a service should.
#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

#include "marc/service/runtime.hpp"

int main(int argc, char** argv) {
  marc::service::Options opt;
  opt.agent_id = "stuck";
  std::string mode = "no";
  return marc::service::run(
      argc, argv, "a service that does not stop (tests)", opt,
      [&](CLI::App& app) { app.add_option("--stuck", mode, "no | loop | teardown")->required(); },
      [&](marc::service::Context& ctx) {
        if (mode == "teardown") {
          std::atexit([] {
            for (int i = 0; i < 600; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
          });
        }
        ctx.log.info("ready");
        for (int i = 0; i < 600; ++i) {  // 60 s at most
          if (mode != "loop" && ctx.stopping()) return 0;
          ctx.waker.wait_for(std::chrono::milliseconds(100));
        }
        return 1;
      });
}
