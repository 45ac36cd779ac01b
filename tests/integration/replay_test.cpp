// Recordings against the live system (docs/recording.md §9): a lockstep case-2 run of the
// `agents` system recorded and replayed into a fresh monitor, which must give the recorded
// monitor's fault vectors window by window; a starved recorder's lost-sample count.
// Domain ids 220..225 (this file only; 140..149 are plant_loop_test's and launch_test's).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "marc/record/info.hpp"
#include "marc/record/reader.hpp"
#include "marc/types/types.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }
std::string slurp(const fs::path& p) { return marc::test::slurp(p.string()); }
std::string wait_for(const fs::path& path, const std::string& re, std::chrono::seconds limit) {
  return marc::test::wait_for_match(path.string(), re, limit);
}

// Every message of the topics in `want`, decoded, in log-time order.
std::map<std::string, std::vector<nlohmann::json>> decode(const fs::path& file, const std::set<std::string>& want) {
  marc::record::McapReader r(file.string());
  std::map<std::string, std::vector<nlohmann::json>> out;
  r.for_each_message([&](const marc::record::MessageView& m) {
    if (!m.channel || !m.schema || !want.count(m.channel->topic)) return true;
    const auto* type = marc::types::find_type(m.schema->name);
    if (!type) return true;
    void* s = type->create();
    if (type->deserialize(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size(), s)) {
      out[m.channel->topic].push_back(type->to_json(s));
    }
    type->destroy(s);
    return true;
  });
  return out;
}

using Statuses = std::array<int, 7>;

// window index -> the 7 statuses (the last sample of a window, if it came twice).
std::map<std::uint32_t, Statuses> fault_vectors(const std::vector<nlohmann::json>& samples) {
  std::map<std::uint32_t, Statuses> out;
  for (const auto& j : samples) {
    Statuses s{};
    for (std::size_t k = 0; k < s.size(); ++k) s[k] = j["status"][k].get<int>();
    out[j["window"].get<std::uint32_t>()] = s;
  }
  return out;
}

std::string str(const Statuses& s) {
  std::string o;
  for (int v : s) o += (o.empty() ? "" : " ") + std::to_string(v);
  return "[" + o + "]";
}

// The steps of a stream, sorted and unique.
std::set<std::uint64_t> steps_of(const std::vector<nlohmann::json>& samples) {
  std::set<std::uint64_t> s;
  for (const auto& j : samples) s.insert(j["stamp"]["step"].get<std::uint64_t>());
  return s;
}

// The monitor's inputs: the tick carries the step's sensor frame (the per-sensor topics are not
// read by the monitor).
const std::set<std::string> kMonitorInputs{"marc/sim/tick", "marc/estimation/state", "marc/estimation/reference"};

// ------------------------------------------------------------------ replay into a fresh monitor
TEST(Replay, ACase2RecordingReplayedIntoAFreshMonitorGivesTheRecordedFaultVectors) {
  const fs::path dir = fs::temp_directory_path() / ("marc_replay_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  marc::test::set_scenario_env("2", 2, dir, controller);

  // 1. The original run on domain 220, the recorder started first.
  const fs::path orig = dir / "orig.mcap";
  marc::test::Child rec(
      {bin("marc"), "record", "--out", orig.string(), "--dds", "cyclonedds", "--domain", "220", "--duration", "240"},
      (dir / "rec.out").string(), (dir / "rec.err").string());
  ASSERT_FALSE(wait_for(dir / "rec.err", "marc record: domain", 20s).empty()) << slurp(dir / "rec.err");
  {
    marc::test::Child sup({bin("marc"), "launch", "agents", "--domain", "220", "--log-dir", (dir / "logs").string()},
                          (dir / "launch.out").string());
    ASSERT_EQ(sup.wait(200s), 0) << slurp(dir / "launch.out");
  }
  std::this_thread::sleep_for(1s);  // the last samples reach the recorder
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(30s), 0) << slurp(dir / "rec.err");
  ASSERT_NE(slurp(dir / "launch.out").find("reached"), std::string::npos) << slurp(dir / "launch.out");

  std::set<std::string> want = kMonitorInputs;
  want.insert("marc/monitor/fault_vector");
  const auto recorded = decode(orig, want);
  ASSERT_TRUE(recorded.count("marc/monitor/fault_vector")) << slurp(dir / "rec.out");
  const auto original = fault_vectors(recorded.at("marc/monitor/fault_vector"));
  // Where each input stream's recording begins: the first window whose 64 steps are all in the
  // recording of every stream is the first one a fresh monitor can analyse.
  std::uint64_t first_step = 0;
  for (const auto& t : kMonitorInputs) {
    ASSERT_TRUE(recorded.count(t)) << t << "\n" << slurp(dir / "rec.out");
    const auto steps = steps_of(recorded.at(t));
    first_step = std::max(first_step, *steps.begin());
    std::printf("[replay] %s: %zu samples, steps %llu..%llu\n", t.c_str(), recorded.at(t).size(),
                static_cast<unsigned long long>(*steps.begin()), static_cast<unsigned long long>(*steps.rbegin()));
  }
  const auto est_steps = steps_of(recorded.at("marc/estimation/state"));
  // Consecutive from its first step: the recording lost nothing on the way.
  EXPECT_EQ(est_steps.size(), *est_steps.rbegin() - *est_steps.begin() + 1);
  const std::uint32_t first_whole = static_cast<std::uint32_t>((first_step - 1 + 63) / 64 + 1);
  std::printf(
      "[replay] recording begins at step %llu (window %u is the first whole one); original monitor: "
      "%zu fault vectors, windows %u..%u\n",
      static_cast<unsigned long long>(first_step), first_whole, original.size(),
      original.empty() ? 0 : original.begin()->first, original.empty() ? 0 : original.rbegin()->first);

  // 2. A fresh monitor (no --state) alone on domain 221, its fault vectors recorded.
  const fs::path replay = dir / "replay.mcap";
  marc::test::Child rec2({bin("marc"), "record", "--out", replay.string(), "--dds", "cyclonedds", "--domain", "221",
                          "--topics", "^marc/monitor/fault_vector$", "--duration", "240"},
                         (dir / "rec2.out").string(), (dir / "rec2.err").string());
  ASSERT_FALSE(wait_for(dir / "rec2.err", "marc record: domain", 20s).empty()) << slurp(dir / "rec2.err");
  marc::test::Child mon({bin("marc-monitor"), "--clock", "lockstep", "--dds", "cyclonedds", "--domain", "221"},
                        (dir / "monitor2.out").string(), (dir / "monitor2.err").string());
  ASSERT_FALSE(wait_for(dir / "rec2.err", "recording marc/monitor/fault_vector", 20s).empty())
      << slurp(dir / "rec2.err");
  const int played =
      marc::test::Child({bin("marc"), "play", orig.string(), "--dds", "cyclonedds", "--domain", "221", "--topics",
                         "^marc/(sim/tick|estimation/(state|reference))$", "--wait-readers", "20"},
                        (dir / "play.out").string(), (dir / "play.err").string())
          .wait(240s);
  ASSERT_EQ(played, 0) << slurp(dir / "play.err");
  std::this_thread::sleep_for(1s);
  mon.signal(SIGTERM);
  EXPECT_EQ(mon.wait(20s), 0);
  rec2.signal(SIGINT);
  ASSERT_EQ(rec2.wait(30s), 0) << slurp(dir / "rec2.err");
  const std::string play_out = slurp(dir / "play.out");
  for (const auto& t : kMonitorInputs) {
    // Every recorded sample was played (none undecodable, none refused).
    std::smatch m;
    ASSERT_TRUE(std::regex_search(play_out, m, std::regex(t + R"( +(\d+) +(\d+) +(\d+))"))) << play_out;
    EXPECT_EQ(std::stoul(m[1].str()), recorded.at(t).size()) << t << "\n" << play_out;
  }
  const auto fresh_all = decode(replay, {"marc/monitor/fault_vector"});
  ASSERT_TRUE(fresh_all.count("marc/monitor/fault_vector")) << slurp(dir / "rec2.out") << slurp(dir / "monitor2.err");
  const auto fresh = fault_vectors(fresh_all.at("marc/monitor/fault_vector"));
  const std::string mlog = slurp(dir / "monitor2.err") + slurp(dir / "monitor2.out");

  // 3. Window by window: the same 7 statuses.
  std::size_t compared = 0, differ = 0;
  std::string diffs;
  for (const auto& [w, s] : fresh) {
    const auto it = original.find(w);
    if (it == original.end()) continue;
    ++compared;
    if (it->second != s) {
      ++differ;
      diffs += "window " + std::to_string(w) + ": original " + str(it->second) + ", replay " + str(s) + "\n";
    }
  }
  std::printf("[replay] fresh monitor: %zu fault vectors, windows %u..%u; %zu windows compared, %zu differ\n",
              fresh.size(), fresh.empty() ? 0 : fresh.begin()->first, fresh.empty() ? 0 : fresh.rbegin()->first,
              compared, differ);
  EXPECT_EQ(differ, 0u) << diffs << mlog;
  // What the monitors logged of each alarm window: the statuses and whether the window was
  // isolated ("sensor fault being handled: unmodelled network held"), which the statuses alone
  // do not show (an isolated window reports f_unc = 1 whatever its errors were).
  auto alarms = [](const std::string& log) {
    std::map<std::uint32_t, std::string> out;
    const std::regex rx(R"(window (\d+): fault vector (\[[^\]]*\][^\n]*))");
    for (std::sregex_iterator it(log.begin(), log.end(), rx), e; it != e; ++it) {
      out[static_cast<std::uint32_t>(std::stoul((*it)[1].str()))] = (*it)[2].str();
    }
    return out;
  };
  const auto orig_alarms = alarms(slurp(dir / "logs" / "monitor.log"));
  const auto fresh_alarms = alarms(mlog);
  EXPECT_FALSE(orig_alarms.empty());
  std::size_t isolated = 0;
  for (const auto& [w, line] : fresh_alarms) {
    if (!original.count(w)) continue;
    const auto it = orig_alarms.find(w);
    ASSERT_NE(it, orig_alarms.end()) << "window " << w << " is an alarm only in the replay: " << line;
    EXPECT_EQ(line, it->second) << "window " << w;
    if (line.find("unmodelled network held") != std::string::npos) ++isolated;
  }
  for (const auto& [w, line] : orig_alarms) {
    if (fresh.count(w)) {
      EXPECT_TRUE(fresh_alarms.count(w)) << "window " << w << " is an alarm only in the original";
    }
  }
  std::printf("[replay] %zu alarm windows in the original, %zu of them isolated in the replay as in the original\n",
              orig_alarms.size(), isolated);
  // The fresh monitor analysed every window from the first whole one of the recording on.
  ASSERT_FALSE(fresh.empty()) << mlog;
  EXPECT_EQ(fresh.begin()->first, first_whole) << mlog;
  std::size_t comparable = 0;
  for (const auto& [w, st] : original) comparable += w >= first_whole ? 1 : 0;
  EXPECT_EQ(compared, comparable) << mlog;
  EXPECT_GT(compared, 20u);
  // enc1 flagged in both (slot 0 not the default category).
  auto flagged_enc1 = [](const std::map<std::uint32_t, Statuses>& fv) {
    for (const auto& [w, s] : fv) {
      if (s[0] >= 2) return true;
    }
    return false;
  };
  EXPECT_TRUE(flagged_enc1(original));
  EXPECT_TRUE(flagged_enc1(fresh)) << mlog;
}

// ------------------------------------------------------------------ a starved recorder
// A recorder stopped (SIGSTOP) for 4 s while a peer writes 6000 GpsSamples (steps 1..6000, one
// every ms, keep-last depth 8): its socket buffer overflows (Cyclone asks for 1 MiB) and the
// writer's history cannot hold what the recorder does not acknowledge, so samples are lost; what is in the file plus
// what the recorder counted as lost (marc.lost_samples) is what was published.
struct Starve {
  std::string recorder_vendor, writer_vendor, reliability;
  int domain;  // one per case: ctest may run them at once
};
void PrintTo(const Starve& s, std::ostream* os) {
  *os << s.recorder_vendor << " recorder, " << s.writer_vendor << " " << s.reliability << " writer, domain "
      << s.domain;
}
class StarvedRecorder : public ::testing::TestWithParam<Starve> {};

TEST_P(StarvedRecorder, CountsWhatItLost) {
  const auto& p = GetParam();
  const fs::path dir = fs::temp_directory_path() / ("marc_starve_" + std::to_string(::getpid()) + "_" +
                                                    p.recorder_vendor + "_" + p.writer_vendor + "_" + p.reliability);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "starved.mcap";
  // Participant leases of 10 s for both (the file's 3 s is shorter than the 4 s stop): starved,
  // not gone. With 3 s the writer dropped the stopped recorder, the samples after the stop never
  // came, and a loss at the tail has no later sample to show its gap (a clean-clone run: 1267
  // recorded, 0 counted of 6000).
  {
    std::string q = marc::test::slurp(MARC_QOS_FILE);
    const std::string from = "lease_duration: 3s";
    ASSERT_NE(q.find(from), std::string::npos);
    q.replace(q.find(from), from.size(), "lease_duration: 10s");
    std::ofstream(dir / "qos.yaml") << q;
    ::setenv("MARC_QOS_FILE", (dir / "qos.yaml").c_str(), 1);
  }
  marc::test::Child rec({bin("marc"), "record", "--out", file.string(), "--dds", p.recorder_vendor, "--domain",
                         std::to_string(p.domain), "--topics", "^test/stream$", "--duration", "60"},
                        (dir / "rec.out").string(), (dir / "rec.err").string());
  ASSERT_FALSE(wait_for(dir / "rec.err", "marc record: domain", 20s).empty()) << slurp(dir / "rec.err");
  marc::test::Child peer({bin("marc_bus_peer"), "stream", "--dds", p.writer_vendor, "--domain",
                          std::to_string(p.domain), "--topic", "test/stream", "--count", "6000", "--period-ms", "1",
                          "--depth", "8", "--reliability", p.reliability, "--linger-ms", "20000"},
                         (dir / "peer.out").string(), (dir / "peer.err").string());
  ASSERT_FALSE(wait_for(dir / "rec.err", "recording test/stream", 20s).empty()) << slurp(dir / "rec.err");
  std::this_thread::sleep_for(700ms);  // the peer's match wait (200 ms) and ~500 samples
  rec.signal(SIGSTOP);
  std::this_thread::sleep_for(4s);
  rec.signal(SIGCONT);
  ASSERT_EQ(peer.wait(30s), 0) << slurp(dir / "peer.err");
  std::this_thread::sleep_for(500ms);
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(30s), 0) << slurp(dir / "rec.err");

  std::smatch m;
  const std::string po = slurp(dir / "peer.out");
  ASSERT_TRUE(std::regex_search(po, m, std::regex(R"(published (\d+))"))) << po << slurp(dir / "peer.err");
  const long published = std::stol(m[1].str());
  const auto b = marc::record::info(file.string());
  long recorded = 0;
  for (const auto& t : b.topics) {
    if (t.topic == "test/stream") recorded = static_cast<long>(t.message_count);
  }
  long lost = -1;
  for (const auto& md : b.metadata) {
    if (md.name == "marc.lost_samples" && md.entries.count("test/stream"))
      lost = std::stol(md.entries.at("test/stream"));
  }
  const auto steps = steps_of(decode(file, {"test/stream"})["test/stream"]);
  std::printf(
      "[starve] %s recorder, %s %s writer: published %ld, recorded %ld (steps %zu distinct, last %llu), "
      "counted lost %ld\n%s",
      p.recorder_vendor.c_str(), p.writer_vendor.c_str(), p.reliability.c_str(), published, recorded, steps.size(),
      steps.empty() ? 0ull : static_cast<unsigned long long>(*steps.rbegin()), lost, slurp(dir / "rec.out").c_str());
  EXPECT_EQ(published, 6000) << po;
  ASSERT_GE(lost, 0) << marc::record::render_info(b);
  EXPECT_LT(recorded, published) << "the recorder was not starved: nothing was lost";
  EXPECT_EQ(static_cast<long>(steps.size()), recorded) << "a sample recorded twice";
  EXPECT_EQ(recorded + lost, published) << slurp(dir / "rec.out");
}

INSTANTIATE_TEST_SUITE_P(Vendors, StarvedRecorder,
                         ::testing::Values(Starve{"cyclonedds", "cyclonedds", "reliable", 222},
                                           Starve{"fastdds", "fastdds", "reliable", 223},
                                           Starve{"cyclonedds", "fastdds", "best_effort", 224},
                                           Starve{"fastdds", "cyclonedds", "best_effort", 225}),
                         [](const auto& tp) {
                           return tp.param.recorder_vendor + "_records_" + tp.param.writer_vendor + "_" +
                                  tp.param.reliability;
                         });

}  // namespace
