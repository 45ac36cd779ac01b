// The thesis's system with every agent a process (marc scenario = marc launch of the shipped
// `agents` system, per seed): case 1 without a false alarm, case 2 detected + excluded (latched
// in the planner's SQLite memory) + goal reached, case 3c detected by the unmodelled network and
// shut down; a command to agents that are not there is retried and then reported.
// Domain ids 90..99 (this file only).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "marc/brains/memory_store.hpp"
#include "marc/train/train.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }

class Agents : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("marc_agents_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    marc::train::TrainOptions t;
    t.seed = 3;
    t.out_dir = dir_ / "train";
    t.evaluate_case1 = false;
    t.write_png = false;
    const auto r = marc::train::train(t);
    ASSERT_TRUE(r.converged);
    controller_ = r.controller_file.string();
  }
  // Runs `marc scenario` and returns its output (stdout).
  static std::string scenario(const std::string& c, int seed, int domain, const std::string& tag,
                              std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{bin("marc"), "scenario", c, "--first-seed", std::to_string(seed),
                                  "--controller", controller_, "--domain", std::to_string(domain),
                                  "--out", (dir_ / tag).string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    marc::test::Child run(argv, (dir_ / (tag + ".out")).string(), (dir_ / (tag + ".err")).string());
    EXPECT_EQ(run.wait(240s), 0) << slurp(dir_ / (tag + ".err"));
    return slurp(dir_ / (tag + ".out"));
  }
  static std::filesystem::path dir_;
  static std::string controller_;
};
std::filesystem::path Agents::dir_;
std::string Agents::controller_;

// The row of seed `seed` in a scenario table.
std::string row_of(const std::string& out, int seed) {
  std::smatch m;
  const std::regex rx("\n" + std::to_string(seed) + " +([^\n]*)");
  return std::regex_search(out, m, rx) ? m[1].str() : "";
}

TEST_F(Agents, Case1ReachesTheGoalWithoutAFalseAlarm) {
  const auto out = scenario("1", 2, 90, "case1");
  const auto row = row_of(out, 2);
  EXPECT_EQ(row.rfind("reached", 0), 0u) << out;
  EXPECT_NE(out.find("alarms 0 "), std::string::npos) << out;
  EXPECT_NE(row.find(" no "), std::string::npos) << "shutdown in case 1:\n" << out;
}

TEST_F(Agents, Case2EncoderDetectedExcludedLatchedAndGoalReached) {
  const auto out = scenario("2", 2, 91, "case2");
  const auto row = row_of(out, 2);
  EXPECT_EQ(row.rfind("reached", 0), 0u) << out;
  EXPECT_NE(row.find("enc1"), std::string::npos) << out;
  EXPECT_NE(row.find("exclude enc1"), std::string::npos) << out;
  EXPECT_EQ(row.find("learn"), std::string::npos) << "a false unmodelled alarm:\n" << out;
  // Detected within the two windows after the fault at 5.00 s.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(row, m, std::regex(R"(([0-9.]+) s +enc1)"))) << row;
  const double t = std::stod(m[1].str());
  EXPECT_GT(t, 5.0);
  EXPECT_LE(t, 5.0 + 2 * 0.64 + 0.01);
  // Latched in the planner's memory on disk (M_r), and the estimator applied it.
  marc::brains::MemoryStore store(dir_ / "case2" / "seed2" / "planner.db");
  EXPECT_TRUE(store.integrity_ok());
  const auto r = store.load_resources();
  EXPECT_TRUE(r.excluded[0]);
  EXPECT_GE(r.r[0], 1e6);
  EXPECT_FALSE(r.excluded[1]);
  EXPECT_NE(slurp(dir_ / "case2" / "seed2" / "logs" / "estimator.log").find("R of enc1 = 1e+12 (excluded)"),
            std::string::npos);
}

TEST_F(Agents, Case3cIsCaughtByTheUnmodelledNetworkAndShutDown) {
  const auto out = scenario("3c", 1, 92, "case3c");
  const auto row = row_of(out, 1);
  EXPECT_NE(row.find("unc"), std::string::npos) << out;
  EXPECT_NE(row.find("shutdown"), std::string::npos) << out;
  EXPECT_NE(row.find(" yes"), std::string::npos) << out;
  const auto ctl = slurp(dir_ / "case3c" / "seed1" / "logs" / "control.3.log");
  EXPECT_NE(ctl.find("mode stopped -> shutdown"), std::string::npos) << ctl;
}

TEST(Planner, ACommandToAgentsThatAreNotThereIsRetriedThenReported) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_planner_alone_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  marc::test::Child planner({bin("marc-planner"), "--domain", "93", "--memory", (dir / "p.db").string(),
                             "--retry-ms", "50", "--retries", "4"},
                            "", (dir / "planner.log").string());
  const auto end = std::chrono::steady_clock::now() + 20s;
  std::string log;
  while (std::chrono::steady_clock::now() < end) {
    log = slurp(dir / "planner.log");
    if (log.find("not acknowledged by control.1, control.2, control.3, control.4 after 4 tries") != std::string::npos) break;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_NE(log.find("not acknowledged by control.1, control.2, control.3, control.4 after 4 tries"),
            std::string::npos) << log;
  planner.signal(SIGTERM);
  EXPECT_EQ(planner.wait(10s), 0);
}

}  // namespace
