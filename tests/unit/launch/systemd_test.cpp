// `marc launch --emit-systemd`: one host's processes as systemd units (marc/launch/systemd.hpp).
#include "marc/launch/systemd.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "marc/launch/system.hpp"

namespace {

using namespace marc;

launch::SystemSpec rover() {
  return launch::parse_system(R"(name: rover
domain: 7
dds: cyclonedds
clock: realtime
hosts:
  base:
  arm:
processes:
  - {name: plant, role: plant, host: arm, args: [--case, "2", --note, "50% of a \"wheel\""], respawn: on-failure,
     backoff: 250ms, max_restarts: 3, rt_priority: 80}
  - {name: navigator, role: navigator, host: arm}
  - {name: planner, role: planner, host: base, dds: fastdds, respawn: on-failure}
mission: {goal: [35, 12.5], tolerance: 0.5, host: arm}
)",
                              "rover.yaml");
}

launch::Supervisor on(const launch::SystemSpec& s, const std::string& host) {
  launch::SupervisorOptions o;
  o.bin_dir = "/opt/marc/bin";
  o.host = host;
  return launch::Supervisor(s, o);
}

TEST(SystemdUnits, OneUnitPerProcessOfTheHostWithItsCommandRestartAndScheduler) {
  const auto s = rover();
  const auto sup = on(s, "arm");
  const auto u = launch::systemd_units(sup, "arm", "/opt/marc/bin/marc");
  ASSERT_EQ(u.size(), 4u);  // plant, navigator, the mission, the target (the planner is base's)
  ASSERT_TRUE(u.count("marc-rover-plant.service"));
  const std::string& p = u.at("marc-rover-plant.service");
  EXPECT_NE(p.find("ExecStart=/opt/marc/bin/marc-plant --name plant --dds cyclonedds --domain 7 --clock realtime "
                   "--case 2 --note \"50%% of a \\\"wheel\\\"\"\n"),
            std::string::npos)
      << p;
  EXPECT_NE(p.find("Restart=on-failure\nRestartSec=250ms\nRestartPreventExitStatus=2\n"), std::string::npos) << p;
  EXPECT_NE(p.find("StartLimitBurst=4\n"), std::string::npos) << p;  // 3 restarts: 4 starts
  EXPECT_NE(p.find("CPUSchedulingPolicy=fifo\nCPUSchedulingPriority=80\n"), std::string::npos) << p;
  EXPECT_NE(p.find("Environment=MARC_LAUNCH_ID=rover-%b\n"), std::string::npos) << p;
  EXPECT_NE(p.find("PartOf=marc-rover.target\n"), std::string::npos) << p;
  const std::string& n = u.at("marc-rover-navigator.service");
  EXPECT_NE(n.find("Restart=no\n"), std::string::npos) << n;
  EXPECT_EQ(n.find("CPUScheduling"), std::string::npos) << n;
  const std::string& m = u.at("marc-rover-mission.service");
  EXPECT_NE(
      m.find("ExecStart=/opt/marc/bin/marc goal 35 12.5 --tolerance 0.5 --dds cyclonedds --domain 7 --wait 120\n"),
      std::string::npos)
      << m;
  EXPECT_NE(m.find("After=marc-rover-navigator.service\n"), std::string::npos) << m;
  EXPECT_NE(m.find("Type=oneshot\n"), std::string::npos) << m;
  const std::string& t = u.at("marc-rover.target");
  EXPECT_NE(t.find("Wants=marc-rover-plant.service marc-rover-navigator.service marc-rover-mission.service\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("WantedBy=multi-user.target\n"), std::string::npos) << t;

  // The other host: its planner on its own vendor, no mission there.
  const auto base = on(s, "base");
  const auto b = launch::systemd_units(base, "base", "/opt/marc/bin/marc");
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NE(
      b.at("marc-rover-planner.service").find("ExecStart=/opt/marc/bin/marc-planner --name planner --dds fastdds "),
      std::string::npos);
  EXPECT_FALSE(b.count("marc-rover-mission.service"));
}

TEST(SystemdUnits, WordsAreQuotedAsSystemdReadsThem) {
  EXPECT_EQ(launch::systemd_word("--case"), "--case");
  EXPECT_EQ(launch::systemd_word(""), "\"\"");
  EXPECT_EQ(launch::systemd_word("a b"), "\"a b\"");
  EXPECT_EQ(launch::systemd_word("100%"), "100%%");
  EXPECT_EQ(launch::systemd_word("${HOME}"), "$${HOME}");
  EXPECT_EQ(launch::systemd_word("say \"hi\"\\"), "\"say \\\"hi\\\"\\\\\"");
}

// systemd's own check of the files, where this machine has systemd-analyze (Debian's systemd
// package; not one scripts/setup installs).
TEST(SystemdUnits, SystemdAnalyzeVerifiesThem) {
  if (::access("/usr/bin/systemd-analyze", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/systemd-analyze";
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("marc_systemd_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  auto s = rover();
  for (auto& p : s.processes) p.exec = "/bin/true";  // verify checks that ExecStart's binary exists
  const auto sup = on(s, "arm");
  std::string files;
  for (const auto& [name, text] : launch::systemd_units(sup, "arm", "/bin/true")) {
    std::ofstream(dir / name) << text;
    files += " " + (dir / name).string();
  }
  const std::string cmd = "cd " + dir.string() + " && SYSTEMD_LOG_LEVEL=warning /usr/bin/systemd-analyze verify" +
                          files + " > " + (dir / "verify.out").string() + " 2>&1";
  const int rc = std::system(cmd.c_str());
  std::ifstream in(dir / "verify.out");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // An unknown key or a bad value is only a warning to verify (exit 0): both are looked for too.
  EXPECT_EQ(rc, 0) << out;
  EXPECT_EQ(out.find("Unknown key"), std::string::npos) << out;
  EXPECT_EQ(out.find("Invalid"), std::string::npos) << out;
  EXPECT_EQ(out.find("Failed to parse"), std::string::npos) << out;
  fs::remove_all(dir);
}

}  // namespace
