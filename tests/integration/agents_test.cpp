// The thesis's system with every agent a process (marc scenario = marc launch of the shipped
// `agents` system, per seed): case 1 without a false alarm, case 2 detected + excluded (latched
// in the planner's SQLite memory) + goal reached, case 3c detected by the unmodelled network and
// shut down; a command to agents that are not there is retried and then reported.
// Domain ids 90..99 (this file only).
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/controller.hpp"
#include "marc/brains/memory_store.hpp"
#include "marc/plant/tracking.hpp"
#include "marc/train/tracking_task.hpp"
#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }

class Agents : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / ("marc_agents_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    controller_ = marc::test::train_controller(dir_).string();
  }
  // Runs `marc scenario` and returns its output (stdout).
  static std::string scenario(const std::string& c, int seed, int domain, const std::string& tag,
                              std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{bin("marc"),    "scenario",           c,
                                  "--first-seed", std::to_string(seed), "--controller",
                                  controller_,    "--domain",           std::to_string(domain),
                                  "--out",        (dir_ / tag).string()};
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
  // The running summary on stderr, one line per finished seed (issue 21 item 6).
  const std::string err = slurp(dir_ / "case1.err");
  EXPECT_NE(err.find("scenario 1: 1 of 1 seed(s) done: reached 1, shutdowns 0, missed 0"), std::string::npos) << err;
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

// Case 4 with an actuator delay of 3 T_s on every motor from step 500: the learned controller
// copes (thesis: "3: fine"), no alarm is needed, the goal is reached.
TEST_F(Agents, Case4WithThreePeriodsOfDelayReachesTheGoal) {
  const auto out = scenario("4", 2, 95, "case4", {"--delay", "3"});
  const auto row = row_of(out, 2);
  EXPECT_EQ(row.rfind("reached", 0), 0u) << out;
  EXPECT_NE(row.find(" no "), std::string::npos) << "shutdown in case 4 (3 Ts):\n" << out;
  EXPECT_NE(slurp(dir_ / "case4" / "seed2" / "logs" / "plant.log").find("preset faults of thesis case 4"),
            std::string::npos);
}

// The exit status and --json hold every seed to the case's expected outcome (issue 18): case 4
// at 10 T_s is the thesis's safe shutdown; whichever way our rover ends it, the row says whether
// that met the expectation, the table marks a miss, and the exit status is 1 exactly then.
TEST_F(Agents, TheExitStatusAndTheJsonRowsSayWhetherEverySeedMetTheThesisOutcome) {
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const auto json = dir_ / "case4-10.json";
  const std::string tag = "case4-10";
  std::vector<std::string> argv{bin("marc"),
                                "scenario",
                                "4",
                                "--delay",
                                "10",
                                "--first-seed",
                                "3",
                                "--controller",
                                controller_,
                                "--domain",
                                std::to_string(domain.id()),
                                "--out",
                                (dir_ / tag).string(),
                                "--json",
                                json.string()};
  marc::test::Child run(argv, (dir_ / (tag + ".out")).string(), (dir_ / (tag + ".err")).string());
  const int rc = run.wait(240s);
  const auto out = slurp(dir_ / (tag + ".out"));
  std::ifstream in(json);
  ASSERT_TRUE(in) << "no --json file; stdout:\n" << out;
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j.at("rows").size(), 1u) << j.dump(2);
  const auto& row = j["rows"][0];
  EXPECT_EQ(j.at("delay_ts"), 10);
  EXPECT_NE(j.at("expected").get<std::string>().find("safe shutdown"), std::string::npos);
  const bool met = row.at("shutdown").get<bool>() && !row.at("reached").get<bool>();
  EXPECT_EQ(row.at("met").get<bool>(), met) << row.dump(2);
  EXPECT_EQ(j.at("missed").get<int>(), met ? 0 : 1);
  EXPECT_EQ(rc, met ? 0 : 1) << out;
  EXPECT_EQ(out.find("MISSED") != std::string::npos, !met) << out;
  std::printf("case 4 at 10 T_s, seed 3: reached %d, shutdown %d, exit %d\n", row["reached"].get<bool>(),
              row["shutdown"].get<bool>(), rc);
}

// The trajectory-tracking task over DDS (issue 18 item 2): `marc scenario track` runs the agents
// system (Rl), fbl-lockstep (Fbl) and fbl-lockstep with K&P's cascade (Fbl-KP) on the figure eight,
// the judge scores the ground truth, and each RMS equals the in-process tracking task of the same
// seed (train's Rl-default/nav, Fbl-simple/nav, Fbl-KP) — the processes add nothing but transport. A
// delay far past Fbl's threshold (45 T_s; in-process none of 20 seeds passes from 35) is not
// tracked: the judge can fail a run, and a sweep judges only its delay 0 (exit 0).
TEST_F(Agents, TheTrackingTaskOverDdsScoresBothControllersAsTheInProcessTask) {
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const auto json = dir_ / "track.json";
  constexpr int kSeed = 500;
  std::vector<std::string> argv{bin("marc"),
                                "scenario",
                                "track",
                                "--first-seed",
                                std::to_string(kSeed),
                                "--controllers",
                                "rl,fbl,fbl-kp",
                                "--controller",
                                controller_,
                                "--domain",
                                std::to_string(domain.id()),
                                "--out",
                                (dir_ / "track").string(),
                                "--json",
                                json.string()};
  marc::test::Child run(argv, (dir_ / "track.out").string(), (dir_ / "track.err").string());
  const int rc = run.wait(240s);
  const auto out = slurp(dir_ / "track.out");
  EXPECT_EQ(rc, 0) << out << slurp(dir_ / "track.err");
  std::ifstream in(json);
  ASSERT_TRUE(in) << out;
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j.at("rows").size(), 3u) << j.dump(2);

  marc::train::TrackingTaskOptions o;
  o.sim.seed = kSeed;
  o.trajectory = marc::plant::parse_track("figure-eight").trajectory;
  const marc::brains::Controller ctl = marc::brains::load_controller_file(controller_);
  for (const auto& row : j["rows"]) {
    const std::string kind = row.at("controller");
    ASSERT_TRUE(row.at("tracking").get<bool>()) << row.dump(2);
    EXPECT_TRUE(row.at("reached").get<bool>()) << row.dump(2);
    EXPECT_FALSE(row.at("shutdown").get<bool>()) << row.dump(2);
    EXPECT_EQ(row.at("first_alarm_s"), nullptr) << "an alarm on the nominal eight:\n" << row.dump(2);
    EXPECT_GE(row.at("track_samples").get<long>(), 6000) << row.dump(2);
    const auto kindc = kind == "rl"    ? marc::train::TrackingController::kRlNav
                       : kind == "fbl" ? marc::train::TrackingController::kFblSimpleNav
                                       : marc::train::TrackingController::kFblKp;
    const auto ip = marc::train::run_tracking_task(kindc, o, ctl);
    const double rms = row.at("rms_error_m").get<double>();
    EXPECT_NEAR(rms, ip.rms_error, 0.01) << kind;
    EXPECT_NEAR(row.at("max_error_m").get<double>(), ip.max_error, 0.02) << kind;
    std::printf("track %s seed %d: over DDS RMS %.4f m max %.4f m, in-process RMS %.4f m max %.4f m\n", kind.c_str(),
                kSeed, rms, row.at("max_error_m").get<double>(), ip.rms_error, ip.max_error);
  }

  const auto json2 = dir_ / "track-delay.json";
  std::vector<std::string> argv2{bin("marc"),
                                 "scenario",
                                 "track",
                                 "--first-seed",
                                 std::to_string(kSeed),
                                 "--controllers",
                                 "fbl",
                                 "--delays",
                                 "0,45",
                                 "--controller",
                                 controller_,
                                 "--domain",
                                 std::to_string(domain.id()),
                                 "--out",
                                 (dir_ / "track-delay").string(),
                                 "--json",
                                 json2.string()};
  marc::test::Child run2(argv2, (dir_ / "track-delay.out").string(), (dir_ / "track-delay.err").string());
  const int rc2 = run2.wait(240s);
  const auto out2 = slurp(dir_ / "track-delay.out");
  EXPECT_EQ(rc2, 0) << out2;
  std::ifstream in2(json2);
  ASSERT_TRUE(in2) << out2;
  const auto j2 = nlohmann::json::parse(in2);
  ASSERT_EQ(j2.at("rows").size(), 2u) << j2.dump(2);
  EXPECT_TRUE(j2["rows"][0].at("reached").get<bool>()) << j2.dump(2);
  EXPECT_EQ(j2["rows"][1].at("delay_ts"), 45);
  EXPECT_FALSE(j2["rows"][1].at("reached").get<bool>()) << "Fbl tracked with 45 T_s of delay:\n" << j2.dump(2);
  EXPECT_EQ(j2.at("thresholds").at(0).at("first_none_ts"), 45) << j2.dump(2);
  EXPECT_NE(out2.find("fbl: fewer than half tracked from 45 T_s, none from 45 T_s"), std::string::npos) << out2;
}

// Case 2 with the vendors mixed across the agents (plant, estimator, control.1/2 on Fast DDS,
// the rest on Cyclone DDS): detected, excluded, goal reached, as on one vendor.
TEST_F(Agents, Case2WithTheVendorsMixedIsDetectedExcludedAndReached) {
  const auto out = scenario("2", 2, 96, "case2mixed", {"--mixed"});
  const auto row = row_of(out, 2);
  EXPECT_EQ(row.rfind("reached", 0), 0u) << out;
  EXPECT_NE(row.find("exclude enc1"), std::string::npos) << out;
  EXPECT_NE(out.find("vendors mixed"), std::string::npos) << out;
}

// Online learning over DDS: the operator orders learning (before the goal, so the session
// starts at step 0); the navigator runs the session (short episodes here, exploring first),
// the four control agents learn their own weights from the shared stream, agree on what the
// tests measured, the planner assembles and stores the result (controller 2, parent 1) and
// resumes the task with it.
TEST_F(Agents, AnOrderedLearningSessionRunsOnTheFourAgentsAndIsStored) {
  const auto run = dir_ / "learn";
  std::filesystem::create_directories(run / "logs");
  const auto yaml = run / "learn.yaml";
  {
    std::ofstream f(yaml);
    f << "version: 1\nname: learn\ndomain: 94\ndds: cyclonedds\nclock: lockstep\nprocesses:\n"
         "  - {name: plant, role: plant, args: [--case, '1', --seed, '4']}\n"
         "  - {name: estimator, role: estimator}\n"
         "  - {name: navigator, role: navigator, args: [--learn-horizon, '300', --learn-test-every, '1', "
         "--learn-no-test-first]}\n"
         "  - {name: monitor, role: monitor}\n"
         "  - {name: planner, role: planner, args: [--memory, '"
      << (run / "planner.db").string()
      // The session's thresholds are above the thesis's (0.04 / 0.16): this test is about the
      // protocol. On this 300-step schedule the online tests do not get better with more
      // episodes (from step 0: omega 0.27 -> 0.35 -> 0.47, and v 0.033 / 0.043 in two runs of
      // the first test): with the thesis's thresholds a session converges in some runs only.
      << "', --controller, '" << controller_ << "', --xi-v, '0.06', --xi-omega, '0.6']}\n";
    for (int k = 1; k <= 4; ++k) {
      f << "  - {name: control." << k << ", role: control, args: [--wheel, '" << k << "']}\n";
    }
  }
  // The order comes before the goal: in lockstep nothing moves before a goal or a session, so
  // the session begins at step 0 with the rover at rest, whenever the order arrives, and the
  // run is the same every time. (Ordered mid-mission it began at whatever step the order
  // landed, 0..64 in clean-clone runs, and its test MSEs ranged v 0.021–0.048, omega
  // 0.14–0.55: converged within the budget in some runs and not in others.)
  const auto out = run / "launch.out";
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--no-mission", "--log-dir", (run / "logs").string()},
                        out.string(), (run / "launch.err").string());
  ASSERT_FALSE(marc::test::wait_for_match((run / "logs" / "planner.log").string(), "action task_enable", 30s).empty())
      << slurp(run / "launch.err");
  marc::test::Child op(
      {bin("marc"), "operator", "learn", "--budget", "60", "--reason", "integration test", "--domain", "94"},
      (run / "operator.out").string(), (run / "operator.err").string());
  EXPECT_EQ(op.wait(30s), 0) << slurp(run / "operator.err");
  ASSERT_FALSE(
      marc::test::wait_for_match((run / "logs" / "navigator.log").string(), R"(session 1 (converged|failed))", 120s)
          .empty())
      << slurp(run / "logs" / "navigator.log");
  // The planner stored it and resumed the task with it (g2); the mission after it is the
  // scenarios' business.
  EXPECT_FALSE(
      marc::test::wait_for_match((run / "logs" / "planner.log").string(), "g2: resume the task with 2", 30s).empty())
      << slurp(run / "logs" / "planner.log");
  EXPECT_FALSE(marc::test::wait_for_match((run / "logs" / "control.1.log").string(), "runs controller 2", 30s).empty());
  sup.signal(SIGTERM);
  EXPECT_EQ(sup.wait(60s), 0) << slurp(out) << slurp(run / "launch.err");

  const auto nav = slurp(run / "logs" / "navigator.log");
  EXPECT_NE(nav.find("learning session 1 (command"), std::string::npos) << nav;
  EXPECT_NE(nav.find("session 1 episode 1: learning"), std::string::npos) << nav;
  EXPECT_NE(nav.find("session 1 converged"), std::string::npos) << nav;
  // Every agent saw the same tests: the same numbers in its log.
  std::string seen;
  for (int k = 1; k <= 4; ++k) {
    const auto ctl = slurp(run / "logs" / ("control." + std::to_string(k) + ".log"));
    std::smatch m;
    ASSERT_TRUE(std::regex_search(
        ctl, m, std::regex(R"(session 1 converged after (\d+ learning episodes, test MSE v \S+ omega \S+))")))
        << ctl;
    if (k == 1) seen = m[1].str();
    EXPECT_EQ(m[1].str(), seen) << "control." << k;
  }
  const auto planner = slurp(run / "logs" / "planner.log");
  EXPECT_NE(planner.find("learned controller from the 4 control agents, session 1"), std::string::npos) << planner;
  // Stored in M_s: controller 2, learned from 1, every agent's block changed.
  marc::brains::MemoryStore store(run / "planner.db");
  EXPECT_TRUE(store.integrity_ok());
  const auto c1 = store.get_controller("1");
  const auto c2 = store.get_controller("2");
  ASSERT_TRUE(c1 && c2) << planner;
  EXPECT_EQ(c2->provenance.parent_id, "1");
  EXPECT_GE(c2->metrics.learning_episodes, 1);
  ASSERT_EQ(c2->weights.size(), 100u);
  for (int k = 0; k < 4; ++k) {
    double d = 0;
    for (int i = 0; i < 25; ++i) d += std::abs(c2->weights[25 * k + i] - c1->weights[25 * k + i]);
    EXPECT_GT(d, 0.0) << "agent " << k + 1 << " did not learn";
  }
}

TEST(Planner, ACommandToAgentsThatAreNotThereIsRetriedThenReported) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_planner_alone_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  marc::test::Child planner({bin("marc-planner"), "--domain", "93", "--memory", (dir / "p.db").string(), "--retry-ms",
                             "50", "--retries", "4"},
                            "", (dir / "planner.log").string());
  const auto end = std::chrono::steady_clock::now() + 20s;
  std::string log;
  while (std::chrono::steady_clock::now() < end) {
    log = slurp(dir / "planner.log");
    if (log.find("not acknowledged by control.1, control.2, control.3, control.4 after 4 tries") != std::string::npos)
      break;
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_NE(log.find("not acknowledged by control.1, control.2, control.3, control.4 after 4 tries"), std::string::npos)
      << log;
  planner.signal(SIGTERM);
  EXPECT_EQ(planner.wait(10s), 0);
}

// A memory edited by hand: a controller whose id is not a number. The planner numbers what it
// stores (the wire carries a uint32 id); it used to throw on such a row (std::stoul) and never
// booted. Now the row is left out of M_s with an error naming the file and the id, the rest
// boots, and the file keeps the row.
TEST(Planner, AControllerWithATextIdInItsMemoryIsLeftOutAndThePlannerBoots) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_planner_textid_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto db = dir / "p.db";
  std::filesystem::remove(db);
  {
    marc::brains::MemoryStore store(db);
    const marc::brains::AgentTeam team(marc::brains::LearnerParams{}, 7);
    ASSERT_TRUE(store.put_controller(marc::brains::export_controller(team, "1")).ok);
    ASSERT_TRUE(store.put_controller(marc::brains::export_controller(team, "my-best")).ok);
  }
  marc::test::Child planner(
      {bin("marc-planner"), "--domain", "97", "--memory", db.string(), "--retry-ms", "50", "--retries", "2"}, "",
      (dir / "planner.log").string());
  const std::string booted = R"(memory \S+ \(revision \d+\): 1 controller\(s\))";
  EXPECT_FALSE(marc::test::wait_for_match((dir / "planner.log").string(), booted, 20s).empty())
      << slurp(dir / "planner.log");
  planner.signal(SIGTERM);
  EXPECT_EQ(planner.wait(10s), 0);
  const auto log = slurp(dir / "planner.log");
  EXPECT_NE(log.find("memory " + db.string() + ": controller id 'my-best' is not a number"), std::string::npos) << log;
  marc::brains::MemoryStore after(db);
  EXPECT_EQ(after.list_controllers().size(), 2u);  // nothing deleted
}

// A controller file that fails the simulated test (issue 23 §2: here random weights, which drive
// the rover nowhere near its references) does not drive: the planner exits with a configuration
// error that names the file and the figures, and stores nothing in M_s.
TEST(Planner, AControllerFileThatFailsTheSimulatedTestIsRefusedAtBoot) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_planner_simtest_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto db = dir / "p.db";
  const auto file = dir / "random.json";
  std::filesystem::remove(db);
  const marc::brains::AgentTeam team(marc::brains::LearnerParams{}, 7);  // random initial weights
  marc::brains::save_controller(marc::brains::export_controller(team, "random-7"), file);
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child planner({bin("marc-planner"), "--domain", std::to_string(domain.id()), "--memory", db.string(),
                             "--controller", file.string()},
                            "", (dir / "planner.log").string());
  EXPECT_EQ(planner.wait(30s), 2);
  const auto log = slurp(dir / "planner.log");
  EXPECT_NE(log.find(file.string() + ": controller 'random-7' failed its simulated test on the nominal rover: MSE v "),
            std::string::npos)
      << log;
  marc::brains::MemoryStore after(db);
  EXPECT_TRUE(after.list_controllers().empty());
}

// The loss of the launcher (issue 23 §4): `marc launch` killed with SIGKILL, its planner gets the
// parent-death SIGTERM, records the stop in its memory (the signal, that its launcher is gone,
// the step and mode) and exits; the next planner on the memory says how the last run ended.
TEST(Planner, KilledWithItsLauncherItRecordsTheAbortAndTheNextOneSaysSo) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_planner_abort_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto db = dir / "p.db";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  {
    std::ofstream f(dir / "sys.yaml");
    f << "version: 1\nname: planner-alone\ndomain: " << domain.id()
      << "\ndds: cyclonedds\nclock: realtime\nprocesses:\n"
         "  - {name: planner, role: planner, args: [--memory, \""
      << db.string() << "\"]}\n";
  }
  marc::test::Child sup(
      {bin("marc"), "launch", (dir / "sys.yaml").string(), "--no-mission", "--log-dir", (dir / "logs").string()},
      (dir / "launch.out").string());
  const std::string pid = marc::test::wait_for_match(
      (dir / "launch.out").string(), R"(planner \(planner, cyclonedds, host local\) started, pid (\d+))", 30s);
  ASSERT_FALSE(pid.empty()) << slurp(dir / "launch.out");
  const auto log = dir / "logs" / "planner.log";
  ASSERT_FALSE(marc::test::wait_for_match(log.string(), R"(memory \S+ \(revision \d+\))", 30s).empty()) << slurp(log);
  sup.signal(SIGKILL);
  EXPECT_EQ(sup.wait(10s), 128 + SIGKILL);
  const std::string recorded = marc::test::wait_for_match(log.string(), "stop recorded in [^\n]*", 20s);
  ASSERT_FALSE(recorded.empty()) << slurp(log);
  // Gone (reaped by init or a subreaper) before the journal is read.
  const auto gone = std::chrono::steady_clock::now() + 10s;
  while (::kill(std::stoi(pid), 0) == 0 && std::chrono::steady_clock::now() < gone) std::this_thread::sleep_for(50ms);
  EXPECT_NE(::kill(std::stoi(pid), 0), 0) << "the planner outlived its launcher";

  marc::brains::MemoryStore store(db);
  const auto stops = store.stops();
  ASSERT_EQ(stops.size(), 1u);
  EXPECT_EQ(stops[0].cause.rfind(
                "signal 15 (Terminated); its launcher is gone (parent " + std::to_string(sup.pid()) + " -> ", 0),
            0u)
      << stops[0].cause;
  EXPECT_FALSE(stops[0].launch.empty());  // MARC_LAUNCH_ID
  EXPECT_FALSE(stops[0].mode.empty());
  EXPECT_EQ(stops[0].time.size(), 20u) << stops[0].time;  // 2026-12-24T08:40:00Z

  // The next planner on this memory, stopped by its own SIGTERM (its parent, this test, lives on).
  marc::test::Child next({bin("marc-planner"), "--domain", std::to_string(domain.id()), "--memory", db.string()}, "",
                         (dir / "next.log").string());
  EXPECT_FALSE(marc::test::wait_for_match((dir / "next.log").string(),
                                          "the last stop on record: [^\n]*its launcher is gone", 30s)
                   .empty())
      << slurp(dir / "next.log");
  next.signal(SIGTERM);
  EXPECT_EQ(next.wait(10s), 0);
  const auto after = marc::brains::MemoryStore(db).stops();
  ASSERT_EQ(after.size(), 2u);
  EXPECT_EQ(after[1].cause, "signal 15 (Terminated)");
  std::filesystem::remove_all(dir);
}

}  // namespace
