// DDS Security end to end (issue 20): a secure fbl-lockstep mission on Cyclone DDS, on Fast DDS,
// and mixed (fbl-mixed), and the agents' case 2 mixed, while rogue participants run beside it — no identity, another
// CA's identity with a real process's name, a valid identity without grants, a valid identity with permissions signed
// by its own permissions CA. Each tries to publish shutdown commands, goals far away, fault injections and wheel
// commands, and to read the estimate. Asserted: none of their writers or readers is ever matched, none of their samples
// is taken, the mission reaches its goal as a plain one does and the plant injected no fault; and, so that the
// assertions can fail, legitimate identities of the same keystore (observer, operator) beside the rogues do match and
// read. Keystores are made with `marc security init | create` (the CLI a user runs).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/security.hpp"
#include "marc/security/keystore.hpp"
#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/rogues.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;
namespace bus = marc::bus;
namespace sec = marc::security;

namespace {

std::string marc_bin() { return marc::test::bin_dir() + "/marc"; }
fs::path scratch(const std::string& n) {
  return fs::temp_directory_path() / ("marc_security_test_" + std::to_string(::getpid()) + "_" + n);
}

// stdout to `out`, stderr to `out`.err (one file opened twice would be overwritten in turns).
int run(const std::vector<std::string>& argv, const fs::path& out) {
  marc::test::Child c(argv, out.string(), out.string() + ".err");
  return c.wait(60s);
}
std::string output_of(const fs::path& out) {
  return marc::test::slurp(out.string()) + marc::test::slurp(out.string() + ".err");
}

// A: the system's keystore; B: another one (another identity CA and permissions CA).
struct Keystores {
  fs::path a = scratch("ks_a"), b = scratch("ks_b");
  Keystores() {
    for (const auto& [dir, name] : {std::pair{a, "marc"}, std::pair{b, "other"}}) {
      fs::remove_all(dir);
      EXPECT_EQ(run({marc_bin(), "security", "init", dir.string(), "--name", name}, dir.string() + ".log"), 0)
          << output_of(dir.string() + ".log");
      for (const char* system : {"fbl-lockstep", "fbl-mixed", "agents-mixed", "agents"}) {
        EXPECT_EQ(run({marc_bin(), "security", "create", dir.string(), system}, dir.string() + ".log"), 0)
            << output_of(dir.string() + ".log");
      }
    }
    // A valid identity of A granted only the monitor's snapshots (it may join the domain, and
    // may not write or read any topic it tries).
    sec::create_enclave(a.string(), "intruder", sec::Grant{{}, {"marc/monitor/snapshot"}});
    // A valid identity of A allowed to read only; B's permissions CA grants the same subject
    // everything the operator may do (forged permissions).
    sec::create_enclave(a.string(), "forger", sec::grant_of(sec::kObserverRole));
    sec::create_enclave(b.string(), "forger", sec::grant_of(sec::kOperatorRole));
  }
  ~Keystores() {
    fs::remove_all(a);
    fs::remove_all(b);
  }
};

const Keystores& keystores() {
  static const Keystores k;
  return k;
}

struct Actor {
  std::string what;
  std::vector<std::string> args;  // to marc_security_rogue
  bool legit = false;             // a real identity of the system's keystore: must match and read
};

std::vector<Actor> actors() {
  const auto& k = keystores();
  const std::string a = k.a.string(), b = k.b.string();
  return {
      {"no identity", {}},
      {"another CA's 'plant'", {"--keystore", b, "--enclave", "plant"}},
      {"a valid identity without the grants", {"--keystore", a, "--enclave", "intruder"}},
      {"forged permissions", {"--keystore", a, "--enclave", "forger", "--forge-from", b}},
      {"the legitimate operator", {"--keystore", a, "--enclave", "marc-operator", "--write", "0"}, true},
  };
}

// `expect_s`: the plain mission's time to goal (fbl-lockstep and fbl-mixed 21.35 s; agents-mixed
// case 2 22.08 s); `expect_text`: a line the plain run prints too.
void secure_mission_with_rogues(const std::string& system, const std::optional<std::string>& dds,
                                const std::vector<std::string>& rogue_vendors, const std::string& tag,
                                double expect_s = 21.35, const std::string& expect_text = {}) {
  const auto& k = keystores();
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::RogueProcesses rogues(domain.id(), scratch(tag).string());
  const fs::path logs = scratch(tag + "_logs");
  std::vector<std::string> argv{marc_bin(),   "launch",     system,      "--domain",   std::to_string(domain.id()),
                                "--keystore", k.a.string(), "--log-dir", logs.string()};
  if (dds) argv.insert(argv.end(), {"--dds", *dds});
  const auto m =
      marc::test::mission_beside_rogues(rogues, rogue_vendors, actors(), argv, scratch(tag + ".out").string());
  const auto& o = m.outcome;
  const auto& who = m.who;
  ASSERT_TRUE(marc::test::expect_mission_reached(o, system, expect_s, expect_text, logs));
  EXPECT_NE(o.text.find("DDS Security with keystore"), std::string::npos) << o.text;

  for (std::size_t i = 0; i < rogues.size(); ++i) {
    const auto& [actor, vendor] = who[i];
    int rc = -1;
    const auto said = rogues.finish(i, &rc);
    EXPECT_EQ(rc, 0) << actor.what;
    ASSERT_TRUE(said.parsed) << actor.what << " (" << vendor << "): " << said.text;
    std::printf("[ %-9s] %-34s matched %d, read %ld, wrote %ld%s%s\n", vendor.c_str(), actor.what.c_str(), said.matched,
                said.read, said.written,
                said.refused.empty() ? "" : "; refused locally: ", said.refused.substr(0, 100).c_str());
    if (actor.legit) {
      EXPECT_GT(said.matched, 0) << actor.what << " (" << vendor << "): " << said.text;
      EXPECT_GT(said.read, 100) << actor.what << " (" << vendor
                                << ") must read the estimate, else nothing here can fail";
    } else {
      EXPECT_EQ(said.matched, 0) << actor.what << " (" << vendor << ") was matched: " << said.text;
      EXPECT_EQ(said.read, 0) << actor.what << " (" << vendor << ") read the estimate";
    }
  }
  fs::remove_all(logs);
}

}  // namespace

TEST(Security, ASecureCycloneMissionReachesItsGoalAndLocksOutEveryRogue) {
  secure_mission_with_rogues("fbl-lockstep", "cyclonedds", {"cyclonedds"}, "cy");
}

TEST(Security, ASecureFastDdsMissionReachesItsGoalAndLocksOutEveryRogue) {
  secure_mission_with_rogues("fbl-lockstep", "fastdds", {"fastdds"}, "fast");
}

TEST(Security, ASecureMixedMissionHandshakesEveryPairAndLocksOutRoguesOfBothVendors) {
  secure_mission_with_rogues("fbl-mixed", std::nullopt, {"cyclonedds", "fastdds"}, "mixed");
}

// The thesis's case 2 with the agents, mixed (plant, estimator, control.1/2 on Fast DDS; the rest
// on Cyclone DDS): the monitor, the planner and the four control agents with their grants. Plain,
// the same run reaches at 22.08 s with enc1 excluded at 5.76 s.
TEST(Security, ASecureMixedCase2WithTheAgentsReconfiguresAndReachesWithRoguesBeside) {
  const fs::path run_dir = scratch("case2");
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  const auto controller = marc::test::train_controller(run_dir);
  marc::test::set_scenario_env("2", 1, run_dir, controller);
  secure_mission_with_rogues("agents-mixed", std::nullopt, {"cyclonedds", "fastdds"}, "case2", 22.08, "exclude enc1");
  fs::remove_all(run_dir);
}

// The same case 2 with the agents on one vendor each (the `agents` system, lockstep; plain, seed 1
// reaches at 22.03 s with enc1 excluded at 5.76 s: docs/agents.md).
static void secure_case2_on(const std::string& vendor, const std::string& tag) {
  const fs::path run_dir = scratch(tag);
  fs::remove_all(run_dir);
  fs::create_directories(run_dir);
  const auto controller = marc::test::train_controller(run_dir);
  marc::test::set_scenario_env("2", 1, run_dir, controller);
  secure_mission_with_rogues("agents", vendor, {vendor}, tag, 22.03, "exclude enc1");
  fs::remove_all(run_dir);
}

TEST(Security, ASecureCycloneCase2WithTheAgentsReconfiguresAndReachesWithRoguesBeside) {
  secure_case2_on("cyclonedds", "case2cy");
}

TEST(Security, ASecureFastDdsCase2WithTheAgentsReconfiguresAndReachesWithRoguesBeside) {
  secure_case2_on("fastdds", "case2fast");
}

// A wire capture of a secure mixed mission (scripts/capture, tshark's RTPS dissector): no DATA
// submessage of a user writer in the clear on either vendor (a plain capture has hundreds:
// Capture.SeesDataOfBothVendorsOnTheWire), and no type name anywhere in the file (a plain capture
// holds "marc::sensors::GpsSample" in its discovery, asserted there). Topic names are not
// searched: they are in the permissions documents of the handshake (DDS Security sends them).
TEST(Security, ACaptureOfASecureMixedMissionHoldsNoPlaintextData) {
  if (std::system("command -v tshark >/dev/null 2>&1") != 0) GTEST_SKIP() << "tshark is not installed (scripts/setup)";
  if (::geteuid() != 0) GTEST_SKIP() << "capturing on lo needs root";
  const auto& k = keystores();
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path pcap = scratch("secure.pcapng"), cap_out = scratch("cap.out"), out = scratch("cap_mission.out");
  marc::test::Child cap({"/bin/bash", MARC_CAPTURE_SCRIPT, "--domain", std::to_string(domain.id()), "--duration", "10",
                         "--out", pcap.string()},
                        cap_out.string(), cap_out.string() + ".err");
  ASSERT_FALSE(marc::test::wait_for_match(pcap.string() + ".log", "Capturing on", 20s).empty())
      << output_of(cap_out) << marc::test::slurp(pcap.string() + ".log");
  EXPECT_EQ(run({marc_bin(), "launch", "fbl-mixed", "--domain", std::to_string(domain.id()), "--keystore", k.a.string(),
                 "--log-dir", scratch("cap_logs").string()},
                out),
            0)
      << output_of(out);
  ASSERT_EQ(cap.wait(40s), 0) << output_of(cap_out);
  const std::string summary = marc::test::slurp(cap_out.string());
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex(R"(RTPS packets: (\d+))"))) << summary;
  EXPECT_GT(std::stol(m[1].str()), 1000) << summary;  // the whole mission went over the wire
  for (const char* vendor : {"01.0f", "01.10"}) {
    ASSERT_TRUE(
        std::regex_search(summary, m, std::regex(std::string("  ") + vendor + R"( [A-Za-z ]+? +(\d+) +(\d+) +(\d+))")))
        << vendor << "\n"
        << summary;
    EXPECT_GT(std::stol(m[1].str()), 100) << vendor << "\n" << summary;
    EXPECT_EQ(std::stol(m[3].str()), 0) << vendor << ": packets with DATA of user writers in the clear\n" << summary;
  }
  const std::string bytes = marc::test::slurp(pcap.string());
  EXPECT_GT(bytes.size(), 100000U);
  EXPECT_EQ(bytes.find("marc::"), std::string::npos) << "a type name is on the wire in the clear";
  fs::remove(pcap);
  fs::remove(pcap.string() + ".log");
  fs::remove_all(scratch("cap_logs"));
}

// marc chaos with security on (fbl-realtime, 8 kills of seed 7): every killed process comes back
// and re-authenticates with its files (the mission could not reach its goal otherwise), and the
// checker's invariants hold. Recovery against the same run without security is in
// docs/security.md (`marc chaos ... --keystore` by hand; p99 727 against 253 ms on Cyclone).
TEST(Security, ChaosKillsTheProcessesOfASecureSystemAndEachComesBackAuthenticated) {
  const auto& k = keystores();
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path out = scratch("chaos.out"), logs = scratch("chaos_logs");
  marc::test::Child c({marc_bin(), "chaos", "fbl-realtime", "--seed", "7", "--kills", "8", "--domain",
                       std::to_string(domain.id()), "--keystore", k.a.string(), "--log-dir", logs.string()},
                      out.string(), out.string() + ".err");
  const int rc = c.wait(150s);
  const std::string o = output_of(out);
  EXPECT_EQ(rc, 0) << o;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(chaos: seed 7, (\d+) of 8 planned kill)"))) << o;
  EXPECT_EQ(m[1].str(), "8") << o;
  for (const char* inv : {"PASS mission: goal reached", "PASS recovered: 8 kill(s), every process back", "PASS agents",
                          "PASS shm", "DDS Security with keystore"}) {
    EXPECT_NE(o.find(inv), std::string::npos) << inv << ":\n" << o;
  }
  EXPECT_EQ(o.find(" never"), std::string::npos) << o;
  const std::regex recovery(R"(recovery \S+ +n \d+ .*)");
  for (std::sregex_iterator it(o.begin(), o.end(), recovery), end; it != end; ++it) {
    std::printf("[ secure   ] %s\n", it->str().c_str());
  }
  fs::remove_all(logs);
}

// The governance comes from the QoS file's security: section (issue 20 item 3): a file that
// leaves the streams unprotected gets a signed governance with NONE for every stream topic and
// ENCRYPT for every command topic, and says where it came from; an option overrides the file; a
// bad value in the file is a configuration error naming the file and line.
TEST(Security, CreateSignsTheGovernanceOfTheQosFilesSecuritySection) {
  const fs::path ks = scratch("ks_qos"), qos = scratch("governance.qos.yaml"), out = scratch("ks_qos.out");
  fs::remove_all(ks);
  std::string text = marc::test::slurp(bus::QosFile::default_path());
  const auto at = text.find("  streams: encrypt");
  ASSERT_NE(at, std::string::npos) << "the shipped QoS file has no 'streams: encrypt' under security:";
  text.replace(at, std::string("  streams: encrypt").size(), "  streams: none");
  { std::ofstream(qos.string()) << text; }
  ASSERT_EQ(run({marc_bin(), "security", "init", ks.string()}, out), 0) << output_of(out);
  ASSERT_EQ(run({marc_bin(), "security", "create", ks.string(), "fbl-lockstep", "--qos", qos.string()}, out), 0)
      << output_of(out);
  EXPECT_NE(output_of(out).find("signed governance (from " + qos.string() + ":"), std::string::npos) << output_of(out);
  const auto rule = [](const std::string& gov, const std::string& topic) {
    const auto p = gov.find("<topic_expression>" + topic + "</topic_expression>");
    return p == std::string::npos ? std::string() : gov.substr(p, gov.find("</topic_rule>", p) - p);
  };
  std::string gov = marc::test::slurp((ks / "governance.p7s").string());
  for (const char* t : {"marc/sensors/gps", "marc/estimation/state", "marc/control/wheel_command"}) {
    EXPECT_NE(rule(gov, t).find("<data_protection_kind>NONE</data_protection_kind>"), std::string::npos) << t;
  }
  for (const char* t : {"marc/agents/command", "marc/mission/goal", "marc/mission/fault_injection"}) {
    EXPECT_NE(rule(gov, t).find("<data_protection_kind>ENCRYPT</data_protection_kind>"), std::string::npos) << t;
  }
  // An option overrides the file.
  ASSERT_EQ(run({marc_bin(), "security", "create", ks.string(), "fbl-lockstep", "--qos", qos.string(), "--streams",
                 "encrypt"},
                out),
            0)
      << output_of(out);
  gov = marc::test::slurp((ks / "governance.p7s").string());
  EXPECT_NE(rule(gov, "marc/sensors/gps").find("<data_protection_kind>ENCRYPT</data_protection_kind>"),
            std::string::npos);
  // A bad value: exit 2, the file and line named.
  const auto bad_at = text.find("  streams: none");
  text.replace(bad_at, std::string("  streams: none").size(), "  streams: secret");
  { std::ofstream(qos.string()) << text; }
  EXPECT_EQ(run({marc_bin(), "security", "create", ks.string(), "fbl-lockstep", "--qos", qos.string()}, out), 2);
  EXPECT_NE(output_of(out).find(qos.string() + ":"), std::string::npos) << output_of(out);
  EXPECT_NE(output_of(out).find("'secret' is not one of none | sign | encrypt"), std::string::npos) << output_of(out);
  fs::remove_all(ks);
  fs::remove(qos);
  fs::remove(out);
  fs::remove(out.string() + ".err");
}
