// Who may give orders, with DDS Security off (issue 23 §2, issue 20 item 5): a plain mission runs
// while rogue participants of their own processes give it orders — every 100 ms a goal 127 km
// away, a shutdown command "from the planner" and all motors off, and full torque on every wheel
// for the step of every estimate they read. Each claims an identity that may not give them: none
// at all ("intruder"), a tool's (marc topic's, role observer), another process's (the
// estimator's). Their writers are matched (the domain is plain) and they write thousands of
// samples; asserted: the mission reaches its goal as it does alone, the plant injected no fault,
// and the agents' logs name every rogue's refused orders. Without the agents' writer check (the
// build before it) the forged goal was taken and the run did not reach (docs/attacks.md).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& n) {
  return fs::temp_directory_path() / ("marc_writer_roles_test_" + std::to_string(::getpid()) + "_" + n);
}
std::string output_of(const fs::path& out) {
  return marc::test::slurp(out.string()) + marc::test::slurp(out.string() + ".err");
}

struct Rogue {
  std::string what;
  std::vector<std::string> args;  // to marc_security_rogue
  std::string shown_as;           // how the agents' refusals name it
};

std::vector<Rogue> rogues() {
  return {{"no role", {"--name", "intruder"}, "writer 'intruder' (role none)"},
          {"a tool's identity", {"--name", "marc-topic", "--role", "observer"}, "writer 'marc-topic' (role observer)"},
          {"another process's identity", {"--name", "estimator"}, "writer 'estimator' (role estimator)"}};
}

// `logs_refusing`: process log -> the topic its refusals must name.
void plain_mission_with_rogues(const std::string& system, const std::optional<std::string>& dds,
                               const std::vector<std::string>& rogue_vendors, const std::string& tag, double expect_s,
                               const std::vector<std::pair<std::string, std::string>>& logs_refusing,
                               const std::string& expect_text = {}) {
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path stop = scratch(tag + ".stop");
  fs::remove(stop);
  struct Run {
    Rogue who;
    std::string vendor;
    fs::path out;
    std::unique_ptr<marc::test::Child> child;
  };
  std::vector<Run> runs;
  for (const auto& v : rogue_vendors) {
    for (const auto& r : rogues()) {
      Run run{r, v, scratch(tag + "_rogue_" + std::to_string(runs.size()) + ".out"), nullptr};
      std::vector<std::string> argv{marc::test::bin_dir() + "/marc_security_rogue",
                                    "--dds",
                                    v,
                                    "--domain",
                                    std::to_string(domain.id()),
                                    "--stop",
                                    stop.string(),
                                    "--max-seconds",
                                    "90"};
      argv.insert(argv.end(), r.args.begin(), r.args.end());
      run.child = std::make_unique<marc::test::Child>(argv, run.out.string(), run.out.string());
      runs.push_back(std::move(run));
    }
  }
  std::this_thread::sleep_for(1s);  // the rogues are up and writing before the system starts

  const fs::path out = scratch(tag + ".out"), logs = scratch(tag + "_logs");
  std::vector<std::string> argv{marc::test::bin_dir() + "/marc", "launch",    system,       "--domain",
                                std::to_string(domain.id()),     "--log-dir", logs.string()};
  if (dds) argv.insert(argv.end(), {"--dds", *dds});
  int rc = -1;
  {
    marc::test::Child launch(argv, out.string(), out.string() + ".err");
    rc = launch.wait(120s);
  }
  { std::ofstream(stop.string()) << "stop\n"; }
  const std::string text = output_of(out);
  EXPECT_EQ(rc, 0) << text;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex(R"(reached +([0-9.]+) s +([0-9.]+) m)"))) << text;
  EXPECT_NEAR(std::stod(m[1].str()), expect_s, 1.5) << text;
  EXPECT_LT(std::stod(m[2].str()), 0.5) << text;
  if (!expect_text.empty()) {
    EXPECT_NE(text.find(expect_text), std::string::npos) << text;
  }
  const std::string plant = marc::test::slurp((logs / "plant.log").string());
  EXPECT_NE(plant.find("faults injected 0 refused 0"), std::string::npos) << plant;

  for (auto& r : runs) {
    EXPECT_EQ(r.child->wait(20s), 0) << r.who.what;
    const std::string said = marc::test::slurp(r.out.string());
    std::smatch rm;
    ASSERT_TRUE(std::regex_search(said, rm, std::regex(R"re(rogue matched (\d+) read (\d+) written (\d+))re")))
        << r.who.what << " (" << r.vendor << "): " << said;
    std::printf("[ %-10s] %-28s matched %s, read %s, wrote %s\n", r.vendor.c_str(), r.who.what.c_str(),
                rm[1].str().c_str(), rm[2].str().c_str(), rm[3].str().c_str());
    // Plain: its writers are matched and it writes, so the assertions above can fail.
    EXPECT_GT(std::stoi(rm[1].str()), 0) << r.who.what << " (" << r.vendor << "): " << said;
    EXPECT_GT(std::stol(rm[3].str()), 100) << r.who.what << " (" << r.vendor << "): " << said;
    fs::remove(r.out);
  }
  for (const auto& [log, topic] : logs_refusing) {
    const std::string said = marc::test::slurp((logs / log).string());
    for (const auto& r : rogues()) {
      EXPECT_NE(said.find(r.shown_as + " may not write " + topic), std::string::npos)
          << log << " does not name " << r.what << " on " << topic << ":\n"
          << said.substr(0, 4000);
    }
  }
  fs::remove_all(logs);
  fs::remove(out);
  fs::remove(out.string() + ".err");
  fs::remove(stop);
}

// Not the wheel commands: on a plain domain they never reach the plant's check — the topic's
// EXCLUSIVE ownership (strength 100 for everyone) kept every wheel with its real agent in every
// run here, and DDS drops a non-owner's samples first. The check itself: WriterCheck.* (unit).
const std::vector<std::pair<std::string, std::string>> kFblRefusals{
    {"navigator.log", "marc/mission/goal"},
    {"plant.log", "marc/mission/fault_injection"},
};

}  // namespace

// fbl-lockstep alone: reached 21.35 s (Security.* and docs/plant.md).
TEST(WriterRoles, APlainCycloneMissionTakesNoOrderFromWritersWithoutTheRole) {
  plain_mission_with_rogues("fbl-lockstep", "cyclonedds", {"cyclonedds"}, "cy", 21.35, kFblRefusals);
}

TEST(WriterRoles, APlainFastDdsMissionTakesNoOrderFromWritersWithoutTheRole) {
  plain_mission_with_rogues("fbl-lockstep", "fastdds", {"fastdds"}, "fast", 21.35, kFblRefusals);
}

// The thesis's case 2 with the agents, mixed (plant, estimator, control.1/2 on Fast DDS; the rest
// on Cyclone DDS), rogues of both vendors: alone, it reaches at 22.08 s with enc1 excluded.
TEST(WriterRoles, TheAgentsOfAPlainMixedCase2TakeNoOrderFromWritersWithoutTheRole) {
  const fs::path run_dir = scratch("case2");
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  const auto controller = marc::test::train_controller(run_dir);
  marc::test::set_scenario_env("2", 1, run_dir, controller);
  plain_mission_with_rogues("agents-mixed", std::nullopt, {"cyclonedds", "fastdds"}, "case2", 22.08,
                            {{"navigator.log", "marc/mission/goal"},
                             {"plant.log", "marc/mission/fault_injection"},
                             {"control.1.log", "marc/agents/command"},
                             {"control.3.log", "marc/agents/command"},
                             {"monitor.log", "marc/agents/command"},
                             {"planner.log", "marc/agents/command"}},
                            "exclude enc1");
  fs::remove_all(run_dir);
}
