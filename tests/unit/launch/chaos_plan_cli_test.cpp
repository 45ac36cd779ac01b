// `marc chaos SYSTEM --plan-only`: the seed's schedule from the marc binary, nothing started (no
// DDS, no child process, no log directory): exit 0, the plan's text on stdout, its JSON with
// --report, both the library's make_plan for the same options.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "marc/launch/chaos.hpp"
#include "marc/launch/system.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

TEST(ChaosPlanOnly, PrintsTheSeedsScheduleAndWritesItsJsonWithoutStartingAnything) {
  const fs::path dir = fs::temp_directory_path() / ("marc_chaos_plan_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto out = dir / "out", err = dir / "err", report = dir / "plan.json", logs = dir / "logs";
  marc::test::Child c({marc::test::bin_dir() + "/marc", "chaos", "agents-realtime", "--plan-only", "--seed", "19",
                       "--kills", "8", "--duration", "22", "--warmup", "2", "--net", "partition control.2 2s",
                       "--log-dir", logs.string(), "--report", report.string()},
                      out.string(), err.string());
  ASSERT_EQ(c.wait(20s), 0) << marc::test::slurp(out.string()) << marc::test::slurp(err.string());

  marc::launch::ChaosOptions o;
  o.seed = 19;
  o.kills = 8;
  o.duration = 22000ms;
  o.warmup = 2000ms;
  o.net = {marc::launch::parse_net_fault("partition control.2 2s")};
  const auto plan =
      marc::launch::make_plan(marc::launch::load_system(marc::launch::resolve_system("agents-realtime")), o);
  const std::string text = marc::test::slurp(out.string());
  EXPECT_EQ(text, plan.text());
  EXPECT_NE(text.find("chaos plan: seed 19, 8 kill(s) in [2.00 s, 22.00 s]"), std::string::npos) << text;
  EXPECT_NE(text.find("net  partition control.2 2s"), std::string::npos) << text;
  EXPECT_EQ(nlohmann::json::parse(marc::test::slurp(report.string())), nlohmann::json::parse(plan.to_json()));
  EXPECT_FALSE(fs::exists(logs));  // nothing ran

  // A bad option is refused as in a run (exit 2, the message names it).
  marc::test::Child bad({marc::test::bin_dir() + "/marc", "chaos", "agents-realtime", "--plan-only", "--only", "plant"},
                        out.string(), err.string());
  EXPECT_EQ(bad.wait(20s), 2);
  EXPECT_NE(marc::test::slurp(err.string()).find("--only plant: no such process"), std::string::npos)
      << marc::test::slurp(err.string());
  fs::remove_all(dir);
}

}  // namespace

namespace {

// One exit-code table (issue 21): every parse error of every binary is 2 (CLI11's own codes were
// 105 validation, 106 required, 109 extras), --help and --version are 0 and say the versions.
TEST(ExitCodes, EveryParseErrorIsTwoAndHelpAndVersionAreZero) {
  const fs::path dir = fs::temp_directory_path() / ("marc_exit_codes_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto out = (dir / "out").string(), err = (dir / "err").string();
  const auto run = [&](std::vector<std::string> argv) {
    argv[0] = marc::test::bin_dir() + "/" + argv[0];
    marc::test::Child c(argv, out, err);
    return c.wait(20s);
  };
  EXPECT_EQ(run({"marc", "launch", "--bogus"}), 2);                                 // extras (109)
  EXPECT_EQ(run({"marc", "chaos"}), 2);                                             // required (106)
  EXPECT_EQ(run({"marc", "chaos", "agents", "--kills", "-3"}), 2);                  // validation (105)
  EXPECT_EQ(run({"marc-planner", "--resume", "bogus"}), 2);                         // a process's option
  EXPECT_EQ(run({"marc", "launch", "agents", "--set", "NOPE=1", "--dry-run"}), 2);  // an unknown argument
  EXPECT_NE(marc::test::slurp(err).find("has no argument NOPE"), std::string::npos) << marc::test::slurp(err);
  EXPECT_EQ(run({"marc", "--help"}), 0);
  EXPECT_NE(marc::test::slurp(out).find("Exit status: 0 done; 1 the job failed"), std::string::npos);
  // Every option's default is in --help (CLI11 shows one only where asked).
  EXPECT_EQ(run({"marc", "record", "--help"}), 0);
  for (const char* d : {"--out TEXT=marc.mcap", "{zstd,lz4,none}=zstd", "=1048576"}) {
    EXPECT_NE(marc::test::slurp(out).find(d), std::string::npos) << d << "\n" << marc::test::slurp(out);
  }
  EXPECT_EQ(run({"marc", "play", "--help"}), 0);
  EXPECT_NE(marc::test::slurp(out).find("--rate FLOAT=1"), std::string::npos) << marc::test::slurp(out);
  EXPECT_EQ(run({"marc-plant", "--help"}), 0);  // a process's own option (before: no default shown)
  EXPECT_NE(marc::test::slurp(out).find("--max-steps UINT=0"), std::string::npos) << marc::test::slurp(out);
  for (const char* bin : {"marc", "marc-plant", "marc-monitor"}) {
    EXPECT_EQ(run({bin, "--version"}), 0) << bin;
    EXPECT_NE(marc::test::slurp(out).find(std::string(bin) + " 0."), std::string::npos) << marc::test::slurp(out);
    EXPECT_NE(marc::test::slurp(out).find("Fast DDS 2."), std::string::npos) << marc::test::slurp(out);
    EXPECT_NE(marc::test::slurp(out).find("Cyclone DDS 0."), std::string::npos) << marc::test::slurp(out);
  }
  // A recording that holds nothing is the job's own failure (a domain no test uses).
  EXPECT_EQ(run({"marc", "record", "--dds", "cyclonedds", "--domain", "231", "--duration", "0.5", "--out",
                 (dir / "empty.mcap").string()}),
            1);
  EXPECT_NE(marc::test::slurp(err).find("nothing recorded"), std::string::npos) << marc::test::slurp(err);
  // No rover on the domain: not reached (1), said as JSON with --json.
  EXPECT_EQ(run({"marc", "outcome", "--json", "--timeout", "0.5", "--domain", "231"}), 1);
  const auto o = nlohmann::json::parse(marc::test::slurp(out));
  EXPECT_FALSE(o["reached"].get<bool>()) << o.dump();
  EXPECT_TRUE(o["time_to_goal_s"].is_null()) << o.dump();
  // --set reaches the processes' arguments (--dry-run prints each command).
  EXPECT_EQ(run({"marc", "launch", "agents", "--dry-run", "--set", "MARC_RUN_DIR=/r", "--set",
                 "MARC_CONTROLLER=/c.json", "--set", "MARC_CASE=3c"}),
            0)
      << marc::test::slurp(err);
  const auto cmds = marc::test::slurp(out);
  EXPECT_NE(cmds.find("--case 3c --seed 1 --delay 3"), std::string::npos) << cmds;
  EXPECT_NE(cmds.find("--memory /r/planner.db --controller /c.json"), std::string::npos) << cmds;
  fs::remove_all(dir);
}

}  // namespace
