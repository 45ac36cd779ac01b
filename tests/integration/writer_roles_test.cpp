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
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/rogues.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& n) {
  return fs::temp_directory_path() / ("marc_writer_roles_test_" + std::to_string(::getpid()) + "_" + n);
}

struct Rogue {
  std::string what;
  std::vector<std::string> args;  // to marc_security_rogue
  std::string shown_as;           // how the agents' refusals name it
};

std::vector<Rogue> rogues_claiming() {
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
  marc::test::RogueProcesses rogues(domain.id(), scratch(tag).string());
  const fs::path logs = scratch(tag + "_logs");
  std::vector<std::string> argv{marc::test::bin_dir() + "/marc", "launch",    system,       "--domain",
                                std::to_string(domain.id()),     "--log-dir", logs.string()};
  if (dds) argv.insert(argv.end(), {"--dds", *dds});
  const auto m =
      marc::test::mission_beside_rogues(rogues, rogue_vendors, rogues_claiming(), argv, scratch(tag + ".out").string());
  const auto& who = m.who;
  ASSERT_TRUE(marc::test::expect_mission_reached(m.outcome, system, expect_s, expect_text, logs));

  for (std::size_t i = 0; i < rogues.size(); ++i) {
    const auto& [r, vendor] = who[i];
    int rc = -1;
    const auto said = rogues.finish(i, &rc);
    EXPECT_EQ(rc, 0) << r.what;
    ASSERT_TRUE(said.parsed) << r.what << " (" << vendor << "): " << said.text;
    std::printf("[ %-10s] %-28s matched %d, read %ld, wrote %ld\n", vendor.c_str(), r.what.c_str(), said.matched,
                said.read, said.written);
    // Plain: its writers are matched and it writes, so the assertions above can fail.
    EXPECT_GT(said.matched, 0) << r.what << " (" << vendor << "): " << said.text;
    EXPECT_GT(said.written, 100) << r.what << " (" << vendor << "): " << said.text;
  }
  for (const auto& [log, topic] : logs_refusing) {
    const std::string said = marc::test::slurp((logs / log).string());
    for (const auto& r : rogues_claiming()) {
      EXPECT_NE(said.find(r.shown_as + " may not write " + topic), std::string::npos)
          << log << " does not name " << r.what << " on " << topic << ":\n"
          << said.substr(0, 4000);
    }
  }
  fs::remove_all(logs);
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
