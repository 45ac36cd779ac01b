// marc record | bag info | play against running systems (issue 7): a lockstep mission recorded
// on Cyclone DDS and on Fast DDS, every message decoded in C++ (TypeEntry + validate) and in
// Node (@foxglove/omgidl-serialization against the schema text in the file), a recorder killed
// with SIGKILL, a recording played into a fresh domain. Domain ids 150..159 (this file only:
// the RecordLockstep processes claim one of 150, 155..159 each).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "marc/record/info.hpp"
#include "marc/record/reader.hpp"
#include "marc/record/writer.hpp"
#include "marc/types/types.hpp"
#include "support/node_tools.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string marc() { return marc::test::bin_dir() + "/marc"; }
std::string tmp(const std::string& n) {
  return (std::filesystem::temp_directory_path() / ("marc_record_test_" + std::to_string(::getpid()) + "_" + n))
      .string();
}
std::string slurp(const std::string& p) { return marc::test::slurp(p); }

const marc::record::TopicInfo* topic(const marc::record::BagInfo& b, const std::string& name) {
  for (const auto& t : b.topics) {
    if (t.topic == name) return &t;
  }
  return nullptr;
}

// Starts a recorder, waits until its participant is up.
std::unique_ptr<marc::test::Child> start_recorder(const std::string& tag, const std::string& vendor, int domain,
                                                  std::vector<std::string> extra = {}) {
  std::vector<std::string> argv{marc(),       "record", "--out",    tmp(tag + ".mcap"),
                                "--dds",      vendor,   "--domain", std::to_string(domain),
                                "--duration", "150"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  auto c = std::make_unique<marc::test::Child>(argv, tmp(tag + ".out"), tmp(tag + ".err"));
  EXPECT_FALSE(marc::test::wait_for_match(tmp(tag + ".err"), "marc record: domain", 20s).empty())
      << slurp(tmp(tag + ".err"));
  return c;
}

// A lockstep mission to its goal (exit 0); returns the steps it took (reached time / T_s).
long run_mission(const std::string& tag, int domain) {
  marc::test::Child sup(
      {marc(), "launch", "fbl-lockstep", "--domain", std::to_string(domain), "--log-dir", tmp(tag + "_logs")},
      tmp(tag + "_launch.out"));
  EXPECT_EQ(sup.wait(150s), 0) << slurp(tmp(tag + "_launch.out"));
  std::smatch m;
  const auto out = slurp(tmp(tag + "_launch.out"));
  if (!std::regex_search(out, m, std::regex(R"(reached +([0-9.]+) s)"))) {
    ADD_FAILURE() << out;
    return 0;
  }
  return std::lround(std::stod(m[1].str()) / 0.01);
}

int run(const std::vector<std::string>& argv, const std::string& out, const std::string& err = {},
        std::chrono::seconds limit = 60s) {
  marc::test::Child c(argv, out, err);
  return c.wait(limit);
}

// Every message of `file`: deserialised with its TypeEntry, validated. Returns topic -> JSON of
// each sample in log-time order.
std::map<std::string, std::vector<nlohmann::json>> decode_all(const std::string& file, std::uint64_t* count = nullptr) {
  marc::record::McapReader r(file);
  std::map<std::string, std::vector<nlohmann::json>> out;
  std::map<std::string, void*> samples;
  std::uint64_t n = 0;
  r.for_each_message([&](const marc::record::MessageView& m) {
    EXPECT_NE(m.channel, nullptr);
    EXPECT_NE(m.schema, nullptr);
    if (!m.channel || !m.schema) return true;
    EXPECT_EQ(m.channel->message_encoding, "cdr");
    EXPECT_EQ(m.schema->encoding, "omgidl");
    const auto* type = marc::types::find_type(m.schema->name);
    EXPECT_NE(type, nullptr) << m.schema->name;
    if (!type) return true;
    EXPECT_EQ(m.channel->metadata.at("type"), m.schema->name);
    void* s = type->create();
    EXPECT_TRUE(type->deserialize(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size(), s))
        << m.channel->topic << " #" << m.sequence;
    std::string why;
    EXPECT_TRUE(type->validate(s, &why)) << m.channel->topic << " #" << m.sequence << ": " << why;
    // Re-serialising gives the stored bytes back (they are Fast CDR's serialisation).
    std::vector<std::uint8_t> again;
    EXPECT_TRUE(type->serialize(s, again));
    EXPECT_EQ(again.size(), m.data.size()) << m.channel->topic;
    out[m.channel->topic].push_back(type->to_json(s));
    type->destroy(s);
    ++n;
    return true;
  });
  if (count) *count = n;
  return out;
}

// ------------------------------------------------------------------ one lockstep mission on Cyclone
// Each test of RecordLockstep is its own process under ctest and records its own mission:
// two of them at once must not share a domain. The first free one of 150, 155..159 is held
// (flock) for the life of the process. The lock files are in /tmp itself, not in the process's
// scratch directory (tests/support/scratch.cpp): every test process must see the same ones.
int claim_domain() {
  for (int d : {150, 155, 156, 157, 158, 159}) {
    const std::string p = "/tmp/marc_record_test_domain_" + std::to_string(d) + ".lock";
    const int fd = ::open(p.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // kept open: released at exit
    if (fd >= 0) ::close(fd);
  }
  return 150;
}

class RecordLockstep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const int domain = claim_domain();
    auto rec = start_recorder("cyc", "cyclonedds", domain, {"--json", tmp("cyc.json")});
    steps_ = run_mission("cyc", domain);
    std::this_thread::sleep_for(1s);  // the last samples reach the recorder
    rec->signal(SIGINT);
    rec_exit_ = rec->wait(30s);
    file_ = tmp("cyc.mcap");
  }
  static inline long steps_ = 0;
  static inline int rec_exit_ = -1;
  static inline std::string file_;
};

TEST_F(RecordLockstep, BagInfoShowsTheSystemTopicsAndTheLatchedGoal) {
  ASSERT_EQ(rec_exit_, 0) << slurp(tmp("cyc.err")) << slurp(tmp("cyc.out"));
  const auto report = slurp(tmp("cyc.out"));
  EXPECT_NE(report.find("recorded "), std::string::npos) << report;
  EXPECT_NE(report.find("(stopped by a signal)"), std::string::npos) << report;

  // --json: the same table, machine-readable; its counts are the file's.
  const auto j = nlohmann::json::parse(slurp(tmp("cyc.json")));
  EXPECT_TRUE(j["stopped_by_signal"].get<bool>());
  EXPECT_EQ(j["files"][0].get<std::string>(), file_);
  std::uint64_t sum = 0;
  const auto in_file = marc::record::info(file_);
  for (const auto& row : j["topics"]) {
    sum += row["messages"].get<std::uint64_t>();
    const auto* t = topic(in_file, row["topic"].get<std::string>());
    ASSERT_NE(t, nullptr) << row.dump();
    EXPECT_EQ(t->message_count, row["messages"].get<std::uint64_t>()) << row.dump();
  }
  EXPECT_EQ(j["messages"].get<std::uint64_t>(), sum);
  EXPECT_NE(report.find("recorded " + std::to_string(sum) + " messages"), std::string::npos) << report;

  ASSERT_EQ(run({marc(), "bag", "info", file_}, tmp("cyc.info")), 0);
  const auto text = slurp(tmp("cyc.info"));
  for (const char* t : {"marc/estimation/state", "marc/estimation/reference", "marc/sensors/encoder", "marc/sim/tick",
                        "marc/control/wheel_command", "marc/mission/goal"}) {
    EXPECT_NE(text.find(t), std::string::npos) << t << "\n" << text;
  }
  EXPECT_NE(text.find("truncated:    no"), std::string::npos) << text;
  EXPECT_NE(text.find("marc.lost_samples"), std::string::npos) << text;
  EXPECT_NE(text.find("zstd"), std::string::npos) << text;

  const auto b = marc::record::info(file_);
  EXPECT_TRUE(b.has_summary);
  EXPECT_FALSE(b.truncated);
  ASSERT_GT(steps_, 1000);
  const auto* st = topic(b, "marc/estimation/state");
  ASSERT_NE(st, nullptr) << text;
  EXPECT_EQ(st->type, "marc::estimation::StateEstimate");
  // The channel says what the writers offered (stream_kept, lockstep: reliable, transient local,
  // no deadline) apart from what this recorder's reader asked (the plain readers' volatile).
  EXPECT_EQ(st->metadata.at("offered_reliability"), "reliable");
  EXPECT_EQ(st->metadata.at("offered_durability"), "transient_local");
  EXPECT_EQ(st->metadata.at("offered_deadline"), "infinite");
  EXPECT_EQ(st->metadata.at("durability"), "volatile");
  // One estimate per step: the mission's steps plus what ran before the goal and after it.
  EXPECT_GE(static_cast<long>(st->message_count), steps_ * 95 / 100) << text;
  EXPECT_LE(static_cast<long>(st->message_count), steps_ * 2) << text;
  EXPECT_EQ(st->metadata.at("reliability"), "reliable");  // lockstep: every stream reliable
  const auto* goal = topic(b, "marc/mission/goal");
  ASSERT_NE(goal, nullptr) << text;
  EXPECT_GE(goal->message_count, 1u);
  EXPECT_EQ(goal->metadata.at("durability"), "transient_local");
  EXPECT_EQ(goal->metadata.at("type"), "marc::mission::Goal");
  for (const auto& m : b.metadata) {
    if (m.name != "marc.lost_samples") continue;
    EXPECT_EQ(m.entries.at("marc/estimation/state"), "0") << text;
  }

  // Not MCAP: a clear error, exit 2.
  {
    std::FILE* f = std::fopen(tmp("not.mcap").c_str(), "w");
    std::fputs("hello, this is not an MCAP file\n", f);
    std::fclose(f);
  }
  EXPECT_EQ(run({marc(), "bag", "info", tmp("not.mcap")}, tmp("not.out"), tmp("not.err")), 2);
  EXPECT_NE(slurp(tmp("not.err")).find("not an MCAP file"), std::string::npos) << slurp(tmp("not.err"));
}

TEST_F(RecordLockstep, EveryMessageDeserialisesAndValidates) {
  ASSERT_EQ(rec_exit_, 0);
  std::uint64_t n = 0;
  const auto all = decode_all(file_, &n);
  EXPECT_EQ(n, marc::record::info(file_).message_count);
  ASSERT_TRUE(all.count("marc/estimation/state"));
  // Steps of the estimate stream advance one by one: nothing was lost (a step may come twice:
  // the lockstep plant re-sends a step while it waits, and the estimator answers it again).
  const auto& s = all.at("marc/estimation/state");
  for (std::size_t i = 1; i < s.size(); ++i) {
    const auto prev = s[i - 1]["stamp"]["step"].get<std::uint64_t>();
    const auto next = s[i]["stamp"]["step"].get<std::uint64_t>();
    ASSERT_TRUE(next == prev || next == prev + 1) << "at " << i << ": step " << prev << " then " << next;
  }
}

TEST_F(RecordLockstep, NodeDecodesEveryMessageAgainstTheSchemaInTheFile) {
  ASSERT_EQ(rec_exit_, 0);
  if (!marc::test::have_node()) GTEST_SKIP() << "node is not installed";
  const std::string work = MARC_NODE_WORK;
  const std::string ready = marc::test::prepare_node_tools(MARC_NODE_SRC, work, {"decode_recording.mjs"});
  ASSERT_TRUE(ready.empty()) << ready;
  const std::string cmd = "cd '" + work + "' && node decode_recording.mjs '" + file_ + "' > '" + tmp("node.json") +
                          "' 2> '" + tmp("node.err") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(tmp("node.err"));
  const auto j = nlohmann::json::parse(slurp(tmp("node.json")));
  const auto cpp = decode_all(file_);
  std::uint64_t total = 0;
  for (const auto& [t, v] : cpp) {
    ASSERT_TRUE(j["topics"].contains(t)) << t;
    EXPECT_EQ(j["topics"][t]["count"].get<std::size_t>(), v.size()) << t;
    total += v.size();
  }
  EXPECT_EQ(j["messages"].get<std::uint64_t>(), total);
  // The last estimate, field by field, as C++ read it (Node gives uint64 as a decimal string).
  const auto& c = cpp.at("marc/estimation/state").back();
  const auto& n = j["topics"]["marc/estimation/state"]["last"];
  EXPECT_EQ(n["stamp"]["step"].get<std::string>(), std::to_string(c["stamp"]["step"].get<std::uint64_t>()));
  EXPECT_DOUBLE_EQ(n["stamp"]["sim_time"].get<double>(), c["stamp"]["sim_time"].get<double>());
  for (const char* f : {"x", "y", "theta", "vx", "omega"}) {
    EXPECT_DOUBLE_EQ(n[f].get<double>(), c[f].get<double>()) << f;
  }
  EXPECT_EQ(n["covariance_diag"].size(), 16u);
  EXPECT_DOUBLE_EQ(n["covariance_diag"][15].get<double>(), c["covariance_diag"][15].get<double>());
  const auto& g = j["topics"]["marc/mission/goal"]["last"];
  const auto& cg = cpp.at("marc/mission/goal").back();
  EXPECT_DOUBLE_EQ(g["x"].get<double>(), cg["x"].get<double>()) << g.dump() << " vs " << cg.dump();
}

TEST_F(RecordLockstep, PlayRepublishesTheRecordingIntoAFreshDomain) {
  ASSERT_EQ(rec_exit_, 0);
  const auto all = decode_all(file_);
  std::set<std::string> recorded;
  for (const auto& s : all.at("marc/estimation/state")) recorded.insert(s.dump());
  marc::test::Child echo({marc(), "topic", "echo", "marc/estimation/state", "--json", "--count", "30", "--timeout",
                          "60", "--domain", "153"},
                         tmp("echo.out"), tmp("echo.err"));
  EXPECT_EQ(run({marc(), "play", file_, "--domain", "153", "--topics", "^marc/(estimation/state|mission/goal)$",
                 "--wait-readers", "20", "--end", "3", "--json", tmp("play.json")},
                tmp("play.out"), tmp("play.err"), 90s),
            0)
      << slurp(tmp("play.err"));
  // The recording's IDL is this build's: no layout warning.
  EXPECT_EQ(slurp(tmp("play.err")).find("another layout"), std::string::npos) << slurp(tmp("play.err"));
  EXPECT_EQ(echo.wait(60s), 0) << slurp(tmp("echo.err"));
  EXPECT_NE(slurp(tmp("play.out")).find("played "), std::string::npos) << slurp(tmp("play.out"));
  const auto pj = nlohmann::json::parse(slurp(tmp("play.json")));
  EXPECT_NE(slurp(tmp("play.out")).find("played " + std::to_string(pj["played"].get<std::uint64_t>()) + " messages"),
            std::string::npos)
      << pj.dump() << slurp(tmp("play.out"));
  EXPECT_EQ(pj["topics"].size(), 2u) << pj.dump();  // the state and the goal
  std::istringstream lines(slurp(tmp("echo.out")));
  int seen = 0;
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    ++seen;
    const auto j = nlohmann::json::parse(line);
    EXPECT_TRUE(recorded.count(j.dump())) << "not a recorded sample: " << line;
  }
  EXPECT_EQ(seen, 30);
}

// `marc topic info`: the topic's two profiles, each endpoint with what it offers or asks, and
// whether every reader matches every writer — here `marc play` as the writer (it offers the
// system writers' stream_kept) and `marc topic echo` as a plain reader (stream).
TEST_F(RecordLockstep, TopicInfoShowsEachEndpointsQosAndThatTheyMatch) {
  ASSERT_EQ(rec_exit_, 0);
  // Both stay while `topic info` listens (it shows the endpoints present at the end of its wait).
  marc::test::Child echo({marc(), "topic", "echo", "marc/estimation/state", "--timeout", "10", "--domain", "163"},
                         tmp("info_echo.out"), tmp("info_echo.err"));
  marc::test::Child play({marc(), "play", file_, "--domain", "163", "--topics", "^marc/estimation/state$", "--loop"},
                         tmp("info_play.out"), tmp("info_play.err"));
  EXPECT_EQ(run({marc(), "topic", "info", "marc/estimation/state", "--domain", "163", "--wait", "2.5"}, tmp("info.out"),
                tmp("info.err"), 30s),
            0)
      << slurp(tmp("info.out")) << slurp(tmp("info.err"));
  play.signal(SIGTERM);
  echo.signal(SIGTERM);
  (void)play.wait(20s);
  (void)echo.wait(20s);
  const auto o = slurp(tmp("info.out"));
  EXPECT_NE(o.find("writers offer stream_kept (reliable, transient_local, deadline 30ms, keep_last 256"),
            std::string::npos)
      << o;
  EXPECT_NE(o.find("plain readers ask stream (best_effort, volatile"), std::string::npos) << o;
  // The player offers the system writers' profile (reliable, transient local), echo asks best effort.
  EXPECT_NE(o.find("reliable, transient_local"), o.rfind("reliable, transient_local"))
      << o;  // the file's and the writer's
  EXPECT_NE(o.find("writer "), std::string::npos) << o;
  EXPECT_NE(o.find("reader "), std::string::npos) << o;
  EXPECT_NE(o.find("every reader matches every writer"), std::string::npos) << o;
}

// A recording made before an IDL change of its type (here PlantTick with one field): `marc play`
// names the topic and the type whose layout differs and the fix, and exits non-zero when nothing
// decodes, instead of reporting "played 0" as a success.
TEST(Record, PlayOfARecordingWithAnotherLayoutOfItsTypeSaysSoAndFails) {
  const std::string file = tmp("old_layout.mcap");
  {
    marc::record::McapWriter w(file);
    const auto schema = w.add_schema("marc::sensors::PlantTick", "omgidl",
                                     "module marc { module sensors {\n  @final\n  struct PlantTick {\n"
                                     "    uint32 run_id;  // an older layout\n  };\n}; };\n");
    const auto ch = w.add_channel(schema, "marc/sim/tick", "cdr", {{"type", "marc::sensors::PlantTick"}});
    const std::uint8_t cdr[] = {0x00, 0x01, 0x00, 0x00, 0x2a, 0x00, 0x00, 0x00};  // CDR LE header + run_id
    for (std::uint32_t i = 0; i < 3; ++i) w.write(ch, i, 1000 + i, 1000 + i, cdr, sizeof cdr);
    w.close();
  }
  EXPECT_EQ(run({marc(), "play", file, "--domain", "154", "--wait-readers", "0"}, tmp("old_play.out"),
                tmp("old_play.err"), 30s),
            1)
      << slurp(tmp("old_play.err"));
  const std::string err = slurp(tmp("old_play.err"));
  EXPECT_NE(err.find("marc/sim/tick: the recording's marc::sensors::PlantTick has another layout than this "
                     "build's"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("play the file with the build that recorded it"), std::string::npos) << err;
  EXPECT_NE(err.find("nothing played: none of the 3 samples selected decodes"), std::string::npos) << err;
}

// ------------------------------------------------------------------ SIGKILL mid-run, late start
TEST(Record, KilledWithSigkillTheFinishedChunksStayReadable) {
  // The system first (stepping with no mission), a goal sent and taken, the recorder later: the
  // goal is in the file only as the navigator's latched TRANSIENT_LOCAL history.
  marc::test::Child sup(
      {marc(), "launch", "fbl-lockstep", "--domain", "151", "--no-mission", "--log-dir", tmp("kill_logs")},
      tmp("kill_launch.out"));
  ASSERT_FALSE(
      marc::test::wait_for_match(tmp("kill_launch.out"), R"(fbl \(\w+, cyclonedds, host local\) started)", 30s).empty())
      << slurp(tmp("kill_launch.out"));
  ASSERT_EQ(run({marc(), "goal", "5", "5", "--domain", "151"}, tmp("kill_goal.out"), tmp("kill_goal.err")), 0)
      << slurp(tmp("kill_goal.err"));
  // Taken, not only acknowledged: 1 in 8 runs under load the navigator's reader had acked it and
  // never delivered it, and this test waited 30 s for a goal nobody pursued.
  EXPECT_NE(slurp(tmp("kill_goal.out")).find("goal: taken by the navigator"), std::string::npos)
      << slurp(tmp("kill_goal.out"));
  std::this_thread::sleep_for(1s);
  auto rec = start_recorder("kill", "cyclonedds", 151, {"--chunk-size", "16384"});
  // Kill only once a few chunks are on disk (read back as the test reads them at the end): a
  // fixed sleep lost the race under ctest -j2 in CI, with the recorder still in discovery.
  const auto enough = [&] {
    try {
      const auto now = marc::record::info(tmp("kill.mcap"));
      const auto* s = topic(now, "marc/estimation/state");
      const auto* g = topic(now, "marc/mission/goal");
      return now.message_count > 100u && s != nullptr && s->message_count > 10u && g != nullptr &&
             g->message_count == 1u;
    } catch (const std::exception&) {
      return false;  // not yet a readable MCAP prefix
    }
  };
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (!enough() && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(100ms);
  if (!enough()) {
    // What each endpoint of the two topics the navigator needs offers and matches, while the
    // system still runs: the evidence for a run that did not start.
    for (const char* t : {"marc/estimation/state", "marc/mission/goal", "marc/estimation/reference"}) {
      (void)run({marc(), "topic", "info", t, "--domain", "151", "--wait", "2"}, tmp("kill_topic.out"),
                tmp("kill_topic.err"), 20s);
      ADD_FAILURE() << "not started; marc topic info " << t << ":\n"
                    << slurp(tmp("kill_topic.out")) << slurp(tmp("kill_topic.err"));
    }
  }
  std::this_thread::sleep_for(300ms);  // a chunk more, so the kill lands while one is being filled
  rec->signal(SIGKILL);
  EXPECT_EQ(rec->wait(10s), 128 + SIGKILL);
  sup.signal(SIGTERM);
  sup.wait(30s);

  ASSERT_EQ(run({marc(), "bag", "info", tmp("kill.mcap")}, tmp("kill.info")), 0) << slurp(tmp("kill.info"));
  const auto text = slurp(tmp("kill.info"));
  EXPECT_NE(text.find("truncated:    yes"), std::string::npos) << text;
  const auto b = marc::record::info(tmp("kill.mcap"));
  EXPECT_TRUE(b.truncated);
  EXPECT_GT(b.message_count, 100u) << text;
  const auto* st = topic(b, "marc/estimation/state");
  ASSERT_NE(st, nullptr) << text;
  EXPECT_GT(st->message_count, 10u);
  const auto* goal = topic(b, "marc/mission/goal");
  ASSERT_NE(goal, nullptr) << text;
  EXPECT_EQ(goal->message_count, 1u) << text;
  std::uint64_t n = 0;
  decode_all(tmp("kill.mcap"), &n);
  EXPECT_EQ(n, b.message_count);
}

// ------------------------------------------------------------------ the same on Fast DDS
// The steps of each stream in the file, and how many the file lacks between its first and last:
// per stream the most frequent step delta is its stride (the recorder's own rule, docs/recording.md
// §7), a delta of k strides lacks k-1 samples.
struct Steps {
  std::uint64_t first = 0, last = 0, count = 0, missing = 0;
};
Steps steps_of(const std::vector<nlohmann::json>& samples) {
  Steps s;
  std::map<std::uint64_t, int> deltas;
  std::vector<std::uint64_t> v;
  for (const auto& j : samples) v.push_back(j["stamp"]["step"].get<std::uint64_t>());
  if (v.empty()) return s;
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i] > v[i - 1]) ++deltas[v[i] - v[i - 1]];
  }
  const std::uint64_t stride =
      deltas.empty()
          ? 1
          : std::max_element(deltas.begin(), deltas.end(), [](auto& a, auto& b) { return a.second < b.second; })->first;
  for (std::size_t i = 1; i < v.size(); ++i) {
    if (v[i] > v[i - 1]) s.missing += (v[i] - v[i - 1]) / stride - 1;
  }
  s.first = v.front();
  s.last = v.back();
  // Distinct steps: a lockstep plant re-sends the tick of a step whose commands are late, and
  // the estimator answers it with that step's estimate again (docs/services.md): a repeat, not
  // a step more.
  s.count = std::set<std::uint64_t>(v.begin(), v.end()).size();
  return s;
}

// A Fast DDS recorder of a Cyclone lockstep mission. A Fast DDS recorder makes its readers on
// discovery (docs/recording.md §7), so a mission started beside it runs on meanwhile: under
// ctest -j2 with two busy loops its readers matched 34 to 760 steps into the mission, in CI
// 1125 of 2135. The way to record a whole lockstep mission is the system without its goal
// (nothing steps: the plant re-sends step 0 until the first commands, the navigator gives no
// reference before a goal) and the goal once the recorder has the first message of the streams
// of step 0. Starved, the recorder may still lose steps (the kernel dropped its UDP datagrams,
// RcvbufErrors +13 405 in one run, and the writers' history did not cover the repair): not the
// recorder's to fix; what it must do is say exactly what it lost and keep the rest whole.
TEST(Record, RecordsOnFastDdsToo) {
  auto rec = start_recorder("fast", "fastdds", 152, {"--compression", "lz4"});
  // fbl-lockstep without its mission, and a plant that stops 65 steps after the goal (reached at
  // step 2135, deterministic): at its goal the rover holds and lockstep would step on at ~3000
  // steps/s. The other writers stay until the recorder has had their repairs (stopped at once,
  // they took with them the samples it still lacked: it had 1473 to 1791 of 2135 steps).
  {
    std::ofstream f(tmp("fast.yaml"));
    f << "version: 1\nname: fbl-lockstep-hold\ndomain: 152\ndds: cyclonedds\nclock: lockstep\nprocesses:\n"
         "  - {name: plant, role: plant, args: [--max-steps, \"2200\"]}\n"
         "  - {name: estimator, role: estimator}\n  - {name: navigator, role: navigator}\n"
         "  - {name: fbl, role: fbl}\n";
  }
  marc::test::Child sup({marc(), "launch", tmp("fast.yaml"), "--no-mission", "--log-dir", tmp("fast_logs")},
                        tmp("fast_launch.out"));
  // Step 0 is the tick, the ground truth and the estimate (the sensors sample from step 1 on).
  for (const char* t : {"marc/sim/tick", "marc/sim/ground_truth", "marc/estimation/state"}) {
    ASSERT_FALSE(marc::test::wait_for_match(tmp("fast.err"), std::string("first message of ") + t, 60s).empty())
        << t << "\n"
        << slurp(tmp("fast.err")) << slurp(tmp("fast_launch.out"));
  }
  ASSERT_EQ(run({marc(), "goal", "35", "35", "--domain", "152"}, tmp("fast_goal.out"), tmp("fast_goal.err")), 0)
      << slurp(tmp("fast_goal.err"));
  const std::string reached =
      marc::test::wait_for_match(tmp("fast_logs") + "/navigator.log", R"(step (\d+): goal \d+ reached at t)", 120s);
  ASSERT_FALSE(reached.empty()) << slurp(tmp("fast_logs") + "/navigator.log");
  const long mission_steps = std::stol(reached);
  ASSERT_FALSE(marc::test::wait_for_match(tmp("fast_launch.out"), "launch: plant exit code 0", 60s).empty())
      << slurp(tmp("fast_launch.out"));
  std::this_thread::sleep_for(2s);  // the repairs of what the recorder lacks
  sup.signal(SIGTERM);
  EXPECT_EQ(sup.wait(30s), 0) << slurp(tmp("fast_launch.out"));
  rec->signal(SIGTERM);
  ASSERT_EQ(rec->wait(30s), 0) << slurp(tmp("fast.err"));

  const auto b = marc::record::info(tmp("fast.mcap"));
  EXPECT_FALSE(b.truncated);
  EXPECT_EQ(b.chunks_by_compression.count("lz4"), 1u);
  const auto* st = topic(b, "marc/estimation/state");
  ASSERT_NE(st, nullptr) << marc::record::render_info(b);
  EXPECT_EQ(st->metadata.at("recorder_vendor"), "fastdds");
  const auto* goal = topic(b, "marc/mission/goal");
  ASSERT_NE(goal, nullptr);
  EXPECT_EQ(goal->metadata.at("durability"), "transient_local");
  std::uint64_t n = 0;
  const auto all = decode_all(tmp("fast.mcap"), &n);
  EXPECT_EQ(n, b.message_count);

  // The report's GAPS column is what the file lacks, stream by stream (single-writer streams).
  const auto report = slurp(tmp("fast.out"));
  std::map<std::string, std::uint64_t> gaps;
  std::regex gaps_row(R"((marc/\S+) +\S+ +\d+ +\d+ +(\d+))");
  for (std::sregex_iterator it(report.begin(), report.end(), gaps_row), e; it != e; ++it) {
    gaps[(*it)[1].str()] = std::stoull((*it)[2].str());
  }
  for (const char* t : {"marc/estimation/state", "marc/estimation/reference", "marc/sensors/gps", "marc/sensors/ins",
                        "marc/sim/tick", "marc/sim/ground_truth"}) {
    ASSERT_TRUE(all.count(t)) << t << "\n" << report;
    ASSERT_TRUE(gaps.count(t)) << t << "\n" << report;
    EXPECT_EQ(steps_of(all.at(t)).missing, gaps.at(t)) << t << "\n" << report;
  }
  // The whole mission is in the file, from step 0 (recorded before the goal) to the goal, at
  // most 10 % of it lost (57 of 2143 was the worst seen). What came after the goal (steps while
  // the test saw the navigator's log and stopped the system) is not the mission's.
  const auto& states = all.at("marc/estimation/state");
  ASSERT_FALSE(states.empty());
  EXPECT_GE(states.back()["stamp"]["step"].get<long>(), mission_steps) << report;
  std::vector<nlohmann::json> mission;
  for (const auto& j : states) {
    if (j["stamp"]["step"].get<long>() <= mission_steps) mission.push_back(j);
  }
  const Steps s = steps_of(mission);
  EXPECT_EQ(s.first, 0u) << report;
  EXPECT_EQ(static_cast<long>(s.last), mission_steps) << report;
  EXPECT_EQ(s.last - s.first + 1, s.count + s.missing);
  EXPECT_LE(s.missing * 10, s.last - s.first + 1) << report;
}

}  // namespace

// marc bag info --json: the facts of the text, machine-readable (issue 21 item 4).
TEST_F(RecordLockstep, BagInfoJsonGivesWhatTheTextSays) {
  ASSERT_EQ(run({marc::test::bin_dir() + "/marc", "bag", "info", "--json", file_}, tmp("info.json")), 0);
  const auto j = nlohmann::json::parse(slurp(tmp("info.json")));
  const auto b = marc::record::info(file_);
  EXPECT_EQ(j["messages"].get<std::uint64_t>(), b.message_count);
  EXPECT_EQ(j["path"].get<std::string>(), file_);
  EXPECT_FALSE(j["truncated"].get<bool>());
  EXPECT_TRUE(j["summary"].get<bool>());
  ASSERT_EQ(j["topics"].size(), b.topics.size());
  for (std::size_t i = 0; i < b.topics.size(); ++i) {
    EXPECT_EQ(j["topics"][i]["topic"].get<std::string>(), b.topics[i].topic);
    EXPECT_EQ(j["topics"][i]["messages"].get<std::uint64_t>(), b.topics[i].message_count);
    EXPECT_EQ(j["topics"][i]["metadata"]["durability"], b.topics[i].metadata.at("durability"));
  }
  EXPECT_EQ(j["chunks"].get<std::uint32_t>(), b.chunk_count);
}

// marc report: the figures and the summary of the recorded Fbl mission (case 1 to (35, 35)).
TEST_F(RecordLockstep, ReportDrawsTheRunAndSummarisesIt) {
  const std::string out = tmp("cyc-report");
  std::filesystem::remove_all(out);
  marc::test::Child rep({marc::test::bin_dir() + "/marc", "report", file_, "--out", out}, tmp("report.out"),
                        tmp("report.err"));
  const int rc = rep.wait(60s);
  const std::string o = marc::test::slurp(tmp("report.out"));
  ASSERT_EQ(rc, 0) << o << marc::test::slurp(tmp("report.err"));
  for (const char* png : {"path", "velocity", "pose", "fault_vector", "torques"}) {
    const auto p = std::filesystem::path(out) / (std::string(png) + ".png");
    ASSERT_TRUE(std::filesystem::exists(p)) << p;
    EXPECT_GT(std::filesystem::file_size(p), 5000u) << p;  // a drawn figure, not an empty canvas
    std::ifstream f(p, std::ios::binary);
    char sig[8] = {};
    f.read(sig, 8);
    EXPECT_EQ(std::string(sig + 1, 3), "PNG") << p;
  }
  // The summary says what the mission did: the lockstep Fbl run reaches (35, 35) at 21.35 s.
  EXPECT_NE(o.find("time to goal                   21.35 s"), std::string::npos) << o;
  EXPECT_NE(o.find("goal                           (35.00, 35.00) m"), std::string::npos) << o;
  const std::string md = marc::test::slurp(out + "/report.md");
  EXPECT_NE(md.find("| time to goal | 21.35 s"), std::string::npos) << md;
  EXPECT_NE(marc::test::slurp(out + "/report.html").find("<img src='path.png'"), std::string::npos);
  // One CSV line per recorded step (the recorder subscribes to a topic once it has discovered
  // its writer: the first tens of steps of a lockstep run can be over by then).
  const std::string csv = marc::test::slurp(out + "/series.csv");
  EXPECT_GE(std::count(csv.begin(), csv.end(), '\n'), steps_ * 9 / 10);
  // Not an MCAP file: a clear error.
  marc::test::Child bad({marc::test::bin_dir() + "/marc", "report", tmp("report.out")}, tmp("report-bad.out"),
                        tmp("report-bad.err"));
  EXPECT_NE(bad.wait(20s), 0);
  EXPECT_NE(marc::test::slurp(tmp("report-bad.err")).find("not an MCAP file"), std::string::npos)
      << marc::test::slurp(tmp("report-bad.err"));
}
