// marc chaos on the shipped agents-realtime system (case 1): every role killed with SIGKILL at a
// seeded moment, and the checker's invariants must hold. The short variant runs in CI (label
// integration); MARC_CHAOS_SEEDS (default 1) and the soak binary run more.
// Domain ids 85 (CI) and 87 (soak).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <string>

#include "support/trained.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

#ifndef MARC_CHAOS_DOMAIN
#define MARC_CHAOS_DOMAIN 85
#endif
#ifndef MARC_CHAOS_SUITE
#define MARC_CHAOS_SUITE Chaos
#endif
#ifndef MARC_CHAOS_DEFAULT_SEEDS
#define MARC_CHAOS_DEFAULT_SEEDS 1
#endif

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }

TEST(MARC_CHAOS_SUITE, EveryRoleKilledOnceAndTheMissionStillReachesItsGoal) {
  const fs::path dir = fs::temp_directory_path() / ("marc_chaos_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const char* env = std::getenv("MARC_CHAOS_SEEDS");
  const int seeds = env ? std::atoi(env) : MARC_CHAOS_DEFAULT_SEEDS;
  ASSERT_GE(seeds, 1);
  for (int seed = 1; seed <= seeds; ++seed) {
    const fs::path run = dir / ("seed" + std::to_string(seed));
    fs::remove_all(run);
    fs::create_directories(run);
    ::setenv("MARC_CASE", "1", 1);
    ::setenv("MARC_SEED", std::to_string(seed).c_str(), 1);
    ::setenv("MARC_DELAY", "3", 1);
    ::setenv("MARC_RUN_DIR", run.c_str(), 1);
    ::setenv("MARC_CONTROLLER", controller.c_str(), 1);
    const fs::path out = run / "chaos.out";
    marc::test::Child c({bin("marc"), "chaos", "agents-realtime", "--seed", std::to_string(seed), "--kills", "8",
                         "--duration", "22", "--domain", std::to_string(MARC_CHAOS_DOMAIN), "--log-dir",
                         (run / "logs").string(), "--report", (run / "report.json").string()},
                        out.string(), (run / "chaos.err").string());
    const int rc = c.wait(150s);
    const std::string o = marc::test::slurp(out.string());
    EXPECT_EQ(rc, 0) << "seed " << seed << ":\n" << o;
    // 8 kills, one per process with respawn (estimator, navigator, monitor, planner, control x4).
    std::smatch m;
    ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(chaos: seed \d+, (\d+) of 8 planned kill)"))) << o;
    EXPECT_EQ(m[1].str(), "8") << o;
    for (const char* inv : {"PASS mission: goal reached", "PASS recovered", "PASS agents", "PASS memory", "PASS shm"}) {
      EXPECT_NE(o.find(inv), std::string::npos) << "seed " << seed << ", " << inv << ":\n" << o;
    }
    // Every kill's recovery was measured (never "never").
    EXPECT_EQ(o.find(" never"), std::string::npos) << o;
  }
}

}  // namespace
