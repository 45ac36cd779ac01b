// Test support: rogue processes (marc_security_rogue, tests/integration/rogue.cpp) beside a
// mission, what each said when it stopped, and one `marc launch` run with its outcome row.
#pragma once

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "support/process.hpp"

namespace marc::test {

struct RogueSaid {
  bool parsed = false;  // its last line was there
  int matched = 0;      // the most endpoints any of its writers and its reader was matched with
  long read = 0;        // estimates it read
  long written = 0;     // samples it wrote
  std::string refused;  // what its own participant refused locally
  std::string text;     // all it said
};

class RogueProcesses {
 public:
  // Files under `prefix` + "_rogue_<i>.out"; the rogues stop when prefix + ".stop" exists.
  RogueProcesses(int domain, std::string prefix) : domain_(domain), prefix_(std::move(prefix)) {
    std::filesystem::remove(stop_file());
  }
  ~RogueProcesses() {
    stop();
    for (std::size_t i = 0; i < children_.size(); ++i) std::filesystem::remove(out_of(i));
    std::filesystem::remove(stop_file());
  }
  RogueProcesses(const RogueProcesses&) = delete;
  RogueProcesses& operator=(const RogueProcesses&) = delete;

  // One more rogue on `vendor` with `args` (its identity and what it tries), for at most 90 s.
  void start(const std::string& vendor, const std::vector<std::string>& args) {
    std::vector<std::string> argv{bin_dir() + "/marc_security_rogue",
                                  "--dds",
                                  vendor,
                                  "--domain",
                                  std::to_string(domain_),
                                  "--stop",
                                  stop_file(),
                                  "--max-seconds",
                                  "90"};
    argv.insert(argv.end(), args.begin(), args.end());
    const std::string out = out_of(children_.size());
    children_.push_back(std::make_unique<Child>(argv, out, out));
  }
  void stop() const { std::ofstream(stop_file()) << "stop\n"; }
  // Waits for rogue `i` (after stop()) and reads its last line; `exit_code` gets its exit code.
  RogueSaid finish(std::size_t i, int* exit_code) {
    *exit_code = children_.at(i)->wait(std::chrono::seconds(20));
    RogueSaid s;
    s.text = slurp(out_of(i));
    std::smatch m;
    if (std::regex_search(s.text, m,
                          std::regex(R"re(rogue matched (\d+) read (\d+) written (\d+) refused "(.*)")re"))) {
      s.parsed = true;
      s.matched = std::stoi(m[1].str());
      s.read = std::stol(m[2].str());
      s.written = std::stol(m[3].str());
      s.refused = m[4].str();
    }
    return s;
  }
  std::size_t size() const { return children_.size(); }

 private:
  std::string stop_file() const { return prefix_ + ".stop"; }
  std::string out_of(std::size_t i) const { return prefix_ + "_rogue_" + std::to_string(i) + ".out"; }
  int domain_;
  std::string prefix_;
  std::vector<std::unique_ptr<Child>> children_;
};

struct LaunchOutcome {
  int rc = -1;
  std::string text;  // stdout and stderr
  bool reached = false;
  double time_s = 0, error_m = 0;  // of the "reached  T s  E m" row
};

// `marc launch ARGS` (argv[0] is the marc binary), stdout to `out`, stderr to `out`.err.
inline LaunchOutcome launch_mission(const std::vector<std::string>& argv, const std::string& out) {
  LaunchOutcome o;
  {
    Child c(argv, out, out + ".err");
    o.rc = c.wait(std::chrono::seconds(120));
  }
  o.text = slurp(out) + slurp(out + ".err");
  std::smatch m;
  if (std::regex_search(o.text, m, std::regex(R"(reached +([0-9.]+) s +([0-9.]+) m)"))) {
    o.reached = true;
    o.time_s = std::stod(m[1].str());
    o.error_m = std::stod(m[2].str());
  }
  std::filesystem::remove(out);
  std::filesystem::remove(out + ".err");
  return o;
}

// A mission beside rogues, as the writer-role and security tests run it: each of `actors`
// (anything with `args`) started once per vendor of `vendors`, 1 s for them to be up and
// writing, then `marc launch ARGV` (launch_mission); the rogues stop when it ends.
// `who[i]`: the actor and the vendor of rogue process i.
template <class A>
struct MissionBesideRogues {
  LaunchOutcome outcome;
  std::vector<std::pair<A, std::string>> who;
};
template <class A>
MissionBesideRogues<A> mission_beside_rogues(RogueProcesses& rogues, const std::vector<std::string>& vendors,
                                             const std::vector<A>& actors, const std::vector<std::string>& argv,
                                             const std::string& out) {
  MissionBesideRogues<A> m;
  for (const auto& v : vendors) {
    for (const auto& a : actors) {
      rogues.start(v, a.args);
      m.who.emplace_back(a, v);
    }
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  m.outcome = launch_mission(argv, out);
  rogues.stop();
  return m;
}

// What both check of such a mission: exit 0, the goal reached within 1.5 s of `expect_s` and
// 0.5 m, `expect_text` (when given) in the output, no fault injection taken by the plant (its
// log in `logs`). False when the goal was not reached (the caller stops there).
inline bool expect_mission_reached(const LaunchOutcome& o, const std::string& system, double expect_s,
                                   const std::string& expect_text, const std::filesystem::path& logs) {
  EXPECT_EQ(o.rc, 0) << o.text;
  EXPECT_TRUE(o.reached) << o.text;
  if (!o.reached) return false;
  std::printf("[ mission  ] %s: reached %.2f s, %.3f m from the goal\n", system.c_str(), o.time_s, o.error_m);
  EXPECT_NEAR(o.time_s, expect_s, 1.5) << o.text;
  EXPECT_LT(o.error_m, 0.5) << o.text;
  if (!expect_text.empty()) {
    EXPECT_NE(o.text.find(expect_text), std::string::npos) << o.text;
  }
  const std::string plant = slurp((logs / "plant.log").string());
  EXPECT_NE(plant.find("faults injected 0 refused 0"), std::string::npos) << plant;
  return true;
}

}  // namespace marc::test
