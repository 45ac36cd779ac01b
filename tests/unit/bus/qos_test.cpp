// QoS files: what loads, and the errors for what does not (file:line, key, fix).
#include <gtest/gtest.h>

#include "marc/bus/qos.hpp"
#include "marc/bus/topics.hpp"

using namespace marc::bus;
using namespace std::chrono_literals;

namespace {

std::string error_of(const std::string& text) {
  try {
    QosFile::parse(text, "test.qos.yaml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Qos, ProjectFileLoadsWithEveryRoleAndTopic) {
  const auto f = QosFile::load(QosFile::default_path());
  for (const char* p : {"stream", "stream_reliable", "stream_exclusive", "state_durable", "state_memory", "events",
                        "status_liveliness", "snapshot"}) {
    EXPECT_TRUE(f.has_profile(p)) << p;
  }
  const auto& status = f.profile_for_topic("marc/agents/status");
  EXPECT_EQ(status.reliability, Reliability::kReliable);
  EXPECT_EQ(status.durability, Durability::kTransientLocal);
  EXPECT_EQ(status.liveliness_lease, 200ms);
  const auto& stream = f.profile("stream");
  EXPECT_EQ(stream.deadline, 30ms);
  EXPECT_EQ(stream.reliability, Reliability::kBestEffort);
  const auto& excl = f.profile("stream_exclusive");
  EXPECT_EQ(excl.ownership, Ownership::kExclusive);
  EXPECT_EQ(excl.deadline, 30ms);  // inherited from `base: stream`
  EXPECT_EQ(f.profile("events").durability_service_depth, 64);
  EXPECT_EQ(f.participant().interface, "lo");
  // Every system topic has a row in the shipped file's table, and nothing else is there.
  EXPECT_EQ(f.topics().size(), marc::topics::all().size());
  for (const auto& t : marc::topics::all()) {
    EXPECT_TRUE(f.topics().count(std::string(t.name))) << t.name << " has no row in the topics table";
  }
}

// The governance of DDS Security by topic class (issue 20 item 3): the shipped file's choice, a
// file that gives some classes, and a bad value or key named with its line.
TEST(Qos, TheSecuritySectionGivesEachTopicClassItsProtection) {
  const auto shipped = QosFile::load(QosFile::default_path());
  EXPECT_GT(shipped.governance().line, 0);
  EXPECT_EQ(shipped.governance().streams, "encrypt");
  EXPECT_EQ(shipped.governance().commands, "encrypt");
  EXPECT_EQ(shipped.governance().discovery, "encrypt");
  const auto f = QosFile::parse("security:\n  streams: none\nprofiles:\n  a: {reliability: reliable}\n", "t.yaml");
  EXPECT_EQ(f.governance().line, 1);
  EXPECT_EQ(f.governance().streams, "none");
  EXPECT_EQ(f.governance().commands, "encrypt");  // not given: the default
  EXPECT_EQ(QosFile::parse("profiles:\n  a: {reliability: reliable}\n", "t.yaml").governance().line, 0);
  EXPECT_EQ(error_of("security:\n  streams: secret\nprofiles:\n  a: {}\n"),
            "test.qos.yaml:2: key 'security: streams': 'secret' is not one of none | sign | encrypt");
  EXPECT_NE(error_of("security:\n  stream: none\nprofiles:\n  a: {}\n")
                .find("test.qos.yaml:2: unknown key 'stream' in security; known keys: commands, discovery, streams"),
            std::string::npos);
}

TEST(Qos, DurationsParse) {
  EXPECT_EQ(parse_duration("250ms"), Duration(250ms));
  EXPECT_EQ(parse_duration("1.5s"), Duration(1500ms));
  EXPECT_EQ(parse_duration("100us"), Duration(100us));
  EXPECT_EQ(parse_duration("infinite"), kInfinite);
  EXPECT_FALSE(parse_duration("250"));
  EXPECT_FALSE(parse_duration("-1s"));
  EXPECT_FALSE(parse_duration("fast"));
  EXPECT_EQ(format_duration(250ms), "250ms");
}

TEST(Qos, BadValueNamesFileLineAndKey) {
  const auto e = error_of("profiles:\n  a:\n    reliability: reliabel\n");
  EXPECT_EQ(e,
            "test.qos.yaml:3: key 'profile 'a': reliability': 'reliabel' is not one of "
            "best_effort | reliable");
}

TEST(Qos, UnknownKeyListsTheKnownOnes) {
  const auto e = error_of("profiles:\n  a:\n    reliability: reliable\n    dept: 3\n");
  EXPECT_NE(e.find("test.qos.yaml:4: unknown key 'dept' in profile 'a'"), std::string::npos) << e;
  EXPECT_NE(e.find("depth"), std::string::npos) << e;
}

TEST(Qos, BadDurationAndRange) {
  EXPECT_NE(error_of("profiles:\n  a:\n    deadline: 30\n")
                .find("test.qos.yaml:3: key 'profile 'a': deadline': '30' is not a duration"),
            std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a:\n    depth: 0\n").find("must be an integer in [1, 100000]"), std::string::npos);
}

TEST(Qos, BrokenYamlGivesTheLine) {
  const auto e = error_of("profiles:\n  a: {reliability: reliable\n  b: 3\n");
  EXPECT_EQ(e.rfind("test.qos.yaml:", 0), 0u) << e;
  EXPECT_NE(e.find("not valid YAML"), std::string::npos) << e;
}

TEST(Qos, UnknownProfileAndUndefinedBase) {
  EXPECT_NE(error_of("profiles:\n  a:\n    base: nothing\n")
                .find("test.qos.yaml:3: profile 'a': base 'nothing' is not defined above it"),
            std::string::npos);
  EXPECT_NE(error_of("profiles:\n  a: {}\ntopics:\n  t: b\n").find("topic 't': unknown profile 'b'"),
            std::string::npos);
  const auto f = QosFile::parse("profiles:\n  a: {}\n", "x.yaml");
  try {
    f.profile("b");
    FAIL() << "no error for an unknown profile";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "x.yaml: unknown QoS profile 'b'; defined: a");
  }
}

// yaml-cpp keeps both entries of a key given twice and a lookup takes the first: the second
// `reliability:` (the one a reader of the file sees last) was silently not applied.
TEST(Qos, AKeyGivenTwiceIsRefusedWithBothLines) {
  EXPECT_EQ(error_of("profiles:\n  cmd:\n    reliability: reliable\n    depth: 4\n    reliability: best_effort\n"),
            "test.qos.yaml:5: key 'reliability' is given twice (first at line 3): keep one");
  EXPECT_EQ(error_of("profiles:\n  a: {}\ntopics:\n  t: a\n  t: a\n"),
            "test.qos.yaml:5: key 't' is given twice (first at line 4): keep one");
  EXPECT_EQ(error_of("profiles:\n  a: {}\nprofiles:\n  b: {}\n"),
            "test.qos.yaml:3: key 'profiles' is given twice (first at line 1): keep one");
}

TEST(Qos, MissingFileSaysHowToFixIt) {
  try {
    QosFile::load("/nonexistent/q.yaml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("MARC_QOS_FILE"), std::string::npos);
  }
}

TEST(Qos, InconsistentLimitsAreRefused) {
  EXPECT_NE(error_of("profiles:\n  a:\n    depth: 10\n    max_samples_per_instance: 5\n")
                .find("depth exceeds max_samples_per_instance"),
            std::string::npos);
  EXPECT_NE(error_of("participant:\n  lease_duration: 1s\n  announcement_period: 2s\nprofiles: {}\n")
                .find("announcement_period must be shorter"),
            std::string::npos);
}

TEST(Qos, ReceiveBufferTakesASizeWithAUnit) {
  EXPECT_EQ(QosFile::load(QosFile::default_path()).participant().receive_buffer, 1 << 20);
  EXPECT_EQ(QosFile::parse("participant:\n  receive_buffer: 512KiB\nprofiles: {}\n", "t").participant().receive_buffer,
            512 << 10);
  EXPECT_EQ(QosFile::parse("participant:\n  receive_buffer: 2MiB\nprofiles: {}\n", "t").participant().receive_buffer,
            2 << 20);
  EXPECT_EQ(QosFile::parse("participant:\n  receive_buffer: 100000\nprofiles: {}\n", "t").participant().receive_buffer,
            100000);
  for (const char* bad : {"1GiB", "1k", "fast", "-1MiB", "1000", "1 MiB"}) {
    const auto e = error_of(std::string("participant:\n  receive_buffer: ") + bad + "\nprofiles: {}\n");
    EXPECT_NE(e.find("test.qos.yaml:2"), std::string::npos) << bad << ": " << e;
    EXPECT_NE(e.find("receive_buffer"), std::string::npos) << e;
    EXPECT_NE(e.find("write e.g. 1MiB"), std::string::npos) << e;
  }
}

// A topic's writers and its plain readers may ask different profiles (issue 23 §7: the
// monitor's streams are kept reliably by their writers, read best effort by everyone else).
TEST(Qos, ATopicCanGiveItsWritersAndItsReadersDifferentProfilesIfTheyMatch) {
  const auto f = QosFile::load(QosFile::default_path());
  for (const char* t : {"marc/sim/tick", "marc/estimation/state", "marc/estimation/reference"}) {
    const auto& w = f.profile_for_topic(t);
    const auto& r = f.reader_profile_for_topic(t);
    EXPECT_EQ(w.name, "stream_kept") << t;
    EXPECT_EQ(w.reliability, Reliability::kReliable) << t;
    EXPECT_EQ(w.durability, Durability::kTransientLocal) << t;
    EXPECT_EQ(w.durability_service_depth, 256) << t;
    EXPECT_EQ(r.name, "stream") << t;
    EXPECT_EQ(r.reliability, Reliability::kBestEffort) << t;
    EXPECT_EQ(unmet_request(w, r), nullptr) << t;  // every plain reader matches the writers
    EXPECT_EQ(unmet_request(w, w), nullptr) << t;
    EXPECT_STREQ(unmet_request(r, w), "reliability") << t;  // a plain writer would not serve the monitor
  }
  // One profile: readers and writers alike.
  EXPECT_EQ(&f.reader_profile_for_topic("marc/sensors/gps"), &f.profile_for_topic("marc/sensors/gps"));

  const std::string head =
      "version: 1\nprofiles:\n  be: {reliability: best_effort}\n  rel: {reliability: reliable}\n"
      "topics:\n";
  const auto e1 = error_of(head + "  t: {writer: be, reader: rel}\n");
  EXPECT_NE(e1.find("test.qos.yaml:6"), std::string::npos) << e1;
  EXPECT_NE(e1.find("topic 't': reader profile 'rel' asks for more (reliability) than writer profile 'be'"),
            std::string::npos)
      << e1;
  const auto e2 = error_of(head + "  t: {writer: rel}\n");
  EXPECT_NE(e2.find("give a profile name, or {writer: PROFILE, reader: PROFILE}"), std::string::npos) << e2;
  const auto e3 = error_of(head + "  t: {writer: rel, reader: nope}\n");
  EXPECT_NE(e3.find("topic 't': unknown profile 'nope'"), std::string::npos) << e3;
  const auto ok = QosFile::parse(head + "  t: {writer: rel, reader: be}\n", "ok");
  EXPECT_EQ(ok.profile_for_topic("t").name, "rel");
  EXPECT_EQ(ok.reader_profile_for_topic("t").name, "be");
}
