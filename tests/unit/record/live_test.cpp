// marc::record::Recorder and Player on the in-memory bus (issue 17 item 5: the transport part of
// `marc record` / `marc play` as a library): what a recording holds and says, and that playing
// it gives a reader the same samples.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/topics.hpp"
#include "marc/record/player.hpp"
#include "marc/record/reader.hpp"
#include "marc/record/recorder.hpp"
#include "marc/record/writer.hpp"
#include "marc/types/types.hpp"
#include "support/memory_bus.hpp"

using namespace marc;
namespace fs = std::filesystem;

namespace {

std::shared_ptr<const bus::QosFile> qos() { return test::shipped_qos(); }
std::unique_ptr<bus::Participant> participant(int domain, const std::string& name) {
  return test::memory_participant(domain, name);
}

std::string tmp(const std::string& name) {
  return (fs::temp_directory_path() / ("marc_live_" + std::to_string(::getpid()) + "_" + name)).string();
}

const std::string kState(topics::kEstimate.name);

estimation::StateEstimate state(std::uint64_t step) {
  estimation::StateEstimate s;
  s.stamp().step(step);
  s.x(0.01 * static_cast<double>(step));
  return s;
}

// A writer of the estimate writes steps 0..99 without 40..44; the recorder sees all it can.
struct Recorded {
  std::string file;
  record::RecordSummary summary;
  std::vector<std::string> said;
};

Recorded record_states(int domain, const std::string& name, record::RecorderOptions o = {}) {
  Recorded out;
  out.file = tmp(name + ".mcap");
  auto rec_part = participant(domain, "recorder");
  auto sys = participant(domain, "estimator");
  o.out = out.file;
  o.command = "live_test";
  o.say = [&out](const std::string& l) { out.said.push_back(l); };
  bus::Waker waker;
  record::Recorder rec(*rec_part, std::move(o), &waker);
  bus::Writer<estimation::StateEstimate> w(*sys, kState, qos()->profile_for_topic(kState));
  (void)rec.poll();  // discovers the writer, makes its reader
  for (std::uint64_t n = 0; n < 100; ++n) {
    if (n >= 40 && n < 45) continue;
    EXPECT_TRUE(w.write(state(n)));
    if (n % 10 == 0) (void)rec.poll();
  }
  out.summary = rec.finish();
  return out;
}

// `o.file` played on domain `domain` (not waiting for readers); what the player said, in order.
struct PlayRun {
  record::PlaySummary summary;
  std::vector<std::string> said;
};
PlayRun play(int domain, record::PlayerOptions o) {
  PlayRun out;
  o.wait_readers_s = 0;
  o.say = [&out](const std::string& l) { out.said.push_back(l); };
  record::Player player(o);
  auto part = participant(domain, "player");
  bus::Waker waker;
  out.summary = player.play(*part, waker);
  return out;
}

TEST(RecorderLive, RecordsAStreamAndSaysWhatItLacks) {
  const Recorded r = record_states(301, "stream");
  ASSERT_EQ(r.summary.topics.size(), 1u);
  const auto& t = r.summary.topics[0];
  EXPECT_EQ(t.topic, kState);
  EXPECT_EQ(t.type, "marc::estimation::StateEstimate");
  EXPECT_EQ(t.messages, 95u);
  EXPECT_EQ(t.gaps, 5u);    // steps 40..44
  EXPECT_EQ(t.missing, 5);  // what marc.lost_samples says
  EXPECT_EQ(t.invalid, 0u);
  EXPECT_EQ(r.summary.messages, 95u);
  ASSERT_EQ(r.summary.files.size(), 1u);
  EXPECT_EQ(r.summary.files[0], r.file);
  EXPECT_NE(std::find(r.said.begin(), r.said.end(), "first message of " + kState), r.said.end());
  ASSERT_FALSE(r.said.empty());
  EXPECT_EQ(r.said[0].rfind("recording " + kState + " (marc::estimation::StateEstimate, ", 0), 0u) << r.said[0];

  record::McapReader reader(r.file);
  ASSERT_EQ(reader.channels().size(), 1u);
  const auto& ch = reader.channels().begin()->second;
  EXPECT_EQ(ch.topic, kState);
  const auto& w = qos()->profile_for_topic(kState);
  EXPECT_EQ(ch.metadata.at("offered_reliability"), std::string(bus::reliability_name(w.reliability)));
  EXPECT_EQ(ch.metadata.at("offered_durability"), std::string(bus::durability_name(w.durability)));
  EXPECT_EQ(ch.metadata.at("recorder_vendor"), "memory");
  // The schema is the type's own IDL, and the channel names its layout.
  const auto& entry = types::entry_of<estimation::StateEstimate>();
  EXPECT_EQ(reader.schemas().begin()->second.data, std::string(entry.schema_idl));
  EXPECT_EQ(reader.schemas().begin()->second.encoding, "omgidl");
  EXPECT_EQ(ch.metadata.at("layout_hash"), record::layout_hash_text(entry.layout_hash));
  std::vector<std::uint64_t> steps;
  reader.for_each_message([&](const record::MessageView& m) {
    std::uint64_t step = 0;
    std::memcpy(&step, m.data.data() + 4, 8);  // XCDR1: the Stamp's step first
    steps.push_back(step);
    return true;
  });
  ASSERT_EQ(steps.size(), 95u);
  EXPECT_EQ(steps.front(), 0u);
  EXPECT_EQ(steps.back(), 99u);
  EXPECT_TRUE(std::is_sorted(steps.begin(), steps.end()));
  std::map<std::string, record::StringMap> md;
  for (const auto& m : reader.metadata()) md[m.name] = m.entries;
  EXPECT_EQ(md["marc.lost_samples"][kState], "5");
  EXPECT_EQ(md["marc.recorder"]["command"], "live_test");
  EXPECT_EQ(md["marc.recorder"]["vendor"], "memory");
  fs::remove(r.file);
}

TEST(RecorderLive, TakesOnlyTheSelectedTopics) {
  record::RecorderOptions o;
  o.exclude.emplace("estimation");
  const Recorded r = record_states(302, "excluded", o);
  EXPECT_TRUE(r.summary.topics.empty());
  EXPECT_EQ(r.summary.messages, 0u);
  fs::remove(r.file);
}

TEST(PlayerLive, GivesAReaderTheRecordedSamples) {
  const Recorded r = record_states(303, "play");
  auto sub = participant(304, "monitor");
  bus::Reader<estimation::StateEstimate> reader(*sub, kState, qos()->reader_profile_for_topic(kState));
  record::PlayerOptions o;
  o.file = r.file;
  o.rate = 1000.0;  // 1 s of recording in 1 ms
  const PlayRun run = play(304, o);
  const record::PlaySummary& s = run.summary;
  const std::vector<std::string>& said = run.said;
  EXPECT_EQ(s.played, 95u);
  EXPECT_EQ(s.rounds, 1);
  EXPECT_FALSE(s.truncated);
  ASSERT_EQ(s.topics.size(), 1u);
  EXPECT_EQ(s.topics[0].topic, kState);
  EXPECT_EQ(s.topics[0].played, 95u);
  EXPECT_EQ(s.topics[0].undecodable, 0u);
  EXPECT_TRUE(said.empty()) << said.front();  // the same layout: nothing to say
  std::vector<std::uint64_t> got;
  estimation::StateEstimate e;
  while (reader.take(e)) {
    got.push_back(e.stamp().step());
    EXPECT_DOUBLE_EQ(e.x(), 0.01 * static_cast<double>(e.stamp().step()));
  }
  // The reader's profile keeps the newest few (a stream): the last step is there, in order.
  ASSERT_FALSE(got.empty());
  EXPECT_EQ(got.back(), 99u);
  EXPECT_TRUE(std::is_sorted(got.begin(), got.end()));
  fs::remove(r.file);
}

// A file written by hand: one channel of `type` on `topic`, one message of `bytes` zero bytes.
void write_one_message(const std::string& file, const std::string& type, const std::string& schema,
                       const std::string& topic, record::StringMap metadata, std::size_t bytes) {
  record::McapWriter w;
  w.open(file, {});
  const auto sc = w.add_schema(type, "omgidl", schema);
  const auto ch = w.add_channel(sc, topic, "cdr", std::move(metadata));
  const std::vector<std::byte> data(bytes, std::byte{0});
  w.write(ch, 1, 1, 1, data);
  w.close();
}

// A recording whose layout hash is not this build's (the IDL changed since): the player says so
// for the topic, and its samples, which do not decode, are counted, not played.
TEST(PlayerLive, ARecordingOfAnotherLayoutIsNamedAndItsSamplesCounted) {
  const std::string file = tmp("other_layout.mcap");
  const auto& entry = types::entry_of<estimation::StateEstimate>();
  write_one_message(file, std::string(entry.name), std::string(entry.schema_idl), kState,
                    {{"type", std::string(entry.name)},
                     {"layout_hash", "0123456789abcdef"},
                     {"offered_reliability", "reliable"},
                     {"offered_durability", "volatile"}},
                    12);  // too short for a StateEstimate
  record::PlayerOptions o;
  o.file = file;
  const PlayRun run = play(306, o);
  const record::PlaySummary& s = run.summary;
  const std::vector<std::string>& said = run.said;
  EXPECT_EQ(s.played, 0u);
  EXPECT_EQ(s.undecodable, 1u);
  ASSERT_FALSE(said.empty());
  EXPECT_EQ(said[0].rfind(kState + ": the recording's marc::estimation::StateEstimate has another layout", 0), 0u)
      << said[0];
  fs::remove(file);
}

TEST(PlayerLive, AFileItCannotReadOrPlayIsAConfigurationError) {
  record::PlayerOptions o;
  o.file = tmp("absent.mcap");
  EXPECT_THROW(record::Player{o}, bus::ConfigError);
  o.rate = 0;
  EXPECT_THROW(record::Player{o}, bus::ConfigError);

  // Every channel of a type this build does not know: nothing to play.
  const std::string file = tmp("foreign.mcap");
  write_one_message(file, "other::Type", "module other { struct Type { long a; }; };", "other/topic",
                    {{"type", "other::Type"}}, 8);
  o.file = file;
  o.rate = 1;
  std::vector<std::string> said;
  o.say = [&said](const std::string& l) { said.push_back(l); };
  record::Player player(o);
  auto part = participant(305, "player");
  bus::Waker waker;
  try {
    (void)player.play(*part, waker);
    ADD_FAILURE() << "played a file of unknown types";
  } catch (const bus::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no playable topic in " + file), std::string::npos) << e.what();
  }
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said[0], "other/topic (type 'other::Type', encoding 'cdr') is not playable by this build: skipped");
  fs::remove(file);
}

// The progress line (issue 21 item 6): a recording of 95 states 10 ms apart (0.94 s) played at
// twice its rate, a line every 100 ms: each names the round, how far into the recording it is
// and the messages played so far, both growing.
TEST(PlayerLive, SaysHowFarItIsWhileItPlays) {
  const Recorded r = record_states(307, "progress");
  const std::string spread = tmp("progress_spread.mcap");
  {
    record::McapReader in(r.file);
    record::McapWriter out;
    out.open(spread, {});
    const auto& sc = in.schemas().begin()->second;
    const auto& ch = in.channels().begin()->second;
    const auto cid =
        out.add_channel(out.add_schema(sc.name, sc.encoding, sc.data), ch.topic, ch.message_encoding, ch.metadata);
    std::uint32_t i = 0;
    in.for_each_message([&](const record::MessageView& m) {
      const std::uint64_t t = 1'000'000'000ull + 10'000'000ull * i;
      out.write(cid, ++i, t, t, m.data);
      return true;
    });
    out.close();
  }
  record::PlayerOptions o;
  o.file = spread;
  o.rate = 2.0;
  o.progress_every = std::chrono::milliseconds(100);
  const PlayRun run = play(308, o);
  EXPECT_EQ(run.summary.played, 95u);
  const std::regex line(R"(round 1, ([0-9.]+) of 0\.9 s of the recording, ([0-9]+) message\(s\) played)");
  std::vector<std::pair<double, int>> progress;
  for (const auto& l : run.said) {
    if (l == "no reader of " + kState + " yet") continue;  // none here: the bus is this test's
    std::smatch m;
    ASSERT_TRUE(std::regex_match(l, m, line)) << "[" << l << "]";
    progress.emplace_back(std::stod(m[1].str()), std::stoi(m[2].str()));
  }
  ASSERT_GE(progress.size(), 2u) << "a 0.47 s play, a line every 0.1 s";
  for (std::size_t k = 1; k < progress.size(); ++k) {
    EXPECT_GT(progress[k].first, progress[k - 1].first);
    EXPECT_GT(progress[k].second, progress[k - 1].second);
  }
  EXPECT_LT(progress.back().second, 95);
  fs::remove(r.file);
  fs::remove(spread);
}

}  // namespace
