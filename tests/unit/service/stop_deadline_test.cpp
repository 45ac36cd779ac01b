// The stop's deadline (service::StopSignal::arm_deadline): a service process that is still
// alive MARC_STOP_DEADLINE_MS after SIGTERM says where it is and ends itself, with the code of
// its body when that had returned (the teardown hangs), else 1.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "support/domains.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
using marc::test::Child;
using marc::test::slurp;
using marc::test::wait_for_match;

namespace {

struct Run {
  int code = -2;
  std::chrono::milliseconds took{0};
  std::string err;
};

Run stop_one(const std::string& mode, const std::string& deadline_ms) {
  const fs::path dir = fs::temp_directory_path() / ("marc_stop_deadline_" + mode + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string err = (dir / "err").string();
  const auto domain = marc::test::lease_domain();
  ::setenv("MARC_STOP_DEADLINE_MS", deadline_ms.c_str(), 1);
  Child c({marc::test::bin_dir() + "/marc_stuck_service", "--dds", "cyclonedds", "--domain",
           std::to_string(domain.id()), "--stuck", mode},
          (dir / "out").string(), err);
  ::unsetenv("MARC_STOP_DEADLINE_MS");
  Run r;
  if (wait_for_match(err, "ready|MARC_STOP_DEADLINE_MS", 10s) != "ready") {  // it did not start
    r.code = c.wait(5s);
    r.err = slurp(err);
    return r;
  }
  const auto t0 = std::chrono::steady_clock::now();
  c.signal(SIGTERM);
  r.code = c.wait(20s);
  r.took = std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - t0);
  r.err = slurp(err);
  fs::remove_all(dir);
  return r;
}

bool have_gdb() { return ::access("/usr/bin/gdb", X_OK) == 0; }

TEST(StopDeadline, AServiceThatStopsIsNotTouched) {
  const auto r = stop_one("no", "300");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_LT(r.took, 3s) << r.err;
  EXPECT_EQ(r.err.find("after its stop request"), std::string::npos) << r.err;
}

TEST(StopDeadline, ALoopThatIgnoresTheStopIsEndedWithCode1AndItsPhase) {
  const auto r = stop_one("loop", "300");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_GE(r.took, 300ms);
  EXPECT_LT(r.took, 12s) << r.err;  // 300 ms + gdb's 5 s at most
  EXPECT_NE(r.err.find("still running 300 ms after its stop request, in phase 'running' (its loop did not end)"),
            std::string::npos)
      << r.err;
  if (have_gdb()) {  // the stacks, or gdb's reason for having none (no ptrace in a container, a slow attach)
    const bool said = r.err.find("Thread ") != std::string::npos || r.err.find("ptrace") != std::string::npos ||
                      r.err.find("gdb took over 5 s") != std::string::npos;
    EXPECT_TRUE(said) << r.err;
  }
}

TEST(StopDeadline, AHungTeardownEndsWithTheBodysCodeAndSaysSo) {
  const auto r = stop_one("teardown", "300");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_LT(r.took, 12s) << r.err;
  EXPECT_NE(r.err.find("stopped (ok)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("in phase 'deleting its DDS participant and exiting' (its work was done: the teardown hangs)"),
            std::string::npos)
      << r.err;
}

TEST(StopDeadline, ABadDeadlineIsAConfigurationError) {
  const auto r = stop_one("no", "soon");
  EXPECT_EQ(r.code, 2) << r.err;  // never ready: it exits at once
  EXPECT_NE(r.err.find("MARC_STOP_DEADLINE_MS: 'soon' is not a number of milliseconds"), std::string::npos) << r.err;
}

}  // namespace
