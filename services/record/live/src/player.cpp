#include "marc/record/player.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

#include "marc/bus/qos.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/record/reader.hpp"
#include "marc/types/types.hpp"

namespace marc::record {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct Played {
  const types::TypeEntry* type = nullptr;
  std::unique_ptr<bus::RawWriter> writer;
  void* sample = nullptr;
  bool other_layout = false;  // recorded with another IDL of its type than this build's
  std::uint64_t count = 0, undecodable = 0, refused = 0;
  ~Played() {
    writer.reset();
    if (sample) type->destroy(sample);
  }
};

// The definition of struct `scoped` (found by its last name) in an IDL text, with comments and
// whitespace removed; empty when the text has none. A recording's layout of a type and this
// build's are the same when these are equal (the recording keeps the IDL it was made with).
std::string struct_layout(std::string_view idl, std::string_view scoped) {
  const auto colon = scoped.rfind("::");
  const std::string name(colon == std::string_view::npos ? scoped : scoped.substr(colon + 2));
  std::string text;  // without comments
  text.reserve(idl.size());
  for (std::size_t i = 0; i < idl.size(); ++i) {
    if (idl.compare(i, 2, "//") == 0) {
      while (i < idl.size() && idl[i] != '\n') ++i;
    } else if (idl.compare(i, 2, "/*") == 0) {
      const auto end = idl.find("*/", i + 2);
      i = end == std::string_view::npos ? idl.size() : end + 1;
    } else {
      text += idl[i];
    }
  }
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("struct\\s+" + name + "\\s*\\{"))) return {};
  const auto begin = static_cast<std::size_t>(m.position(0));
  const auto end = text.find("};", begin);  // the project's structs do not nest
  std::string out;
  for (std::size_t i = begin; i < std::min(end, text.size()); ++i) {
    if (!std::isspace(static_cast<unsigned char>(text[i]))) out += text[i];
  }
  return out;
}

}  // namespace

std::string layout_hash_text(std::uint64_t hash) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(hash));
  return b;
}

struct Player::Impl {
  PlayerOptions opt;
  std::optional<McapReader> reader;
  std::map<std::string, std::unique_ptr<Played>> by_topic;
  std::map<std::uint16_t, Played*> by_channel;

  void say(const std::string& line) const {
    if (opt.say) opt.say(line);
  }
  bool stopped() const { return opt.stop && opt.stop(); }

  // A writer per playable channel's topic, with what its recorded writers offered.
  void make_writers(bus::Participant& part, bus::Waker& waker) {
    std::set<std::string> skipped_topics;
    for (const auto& entry : reader->channels()) {
      const Channel& ch = entry.second;  // a named reference: clang 14 cannot capture a structured binding
      if (opt.include && !std::regex_search(ch.topic, *opt.include)) continue;
      auto md = [&ch](const char* k) {
        auto it = ch.metadata.find(k);
        return it == ch.metadata.end() ? std::string() : it->second;
      };
      std::string tname = md("type");
      if (tname.empty()) {
        if (auto s = reader->schemas().find(ch.schema_id); s != reader->schemas().end()) tname = s->second.name;
      }
      const auto* type = types::find_type(tname);
      if (!type || ch.message_encoding != "cdr") {
        if (skipped_topics.insert(ch.topic).second) {
          say(ch.topic + " (type '" + tname + "', encoding '" + ch.message_encoding +
              "') is not playable by this build: skipped");
        }
        continue;
      }
      auto& p = by_topic[ch.topic];
      if (!p) {
        p = std::make_unique<Played>();
        p->type = type;
        p->sample = type->create();
        // What the recorded writers offered (recordings since 2026-12-24 say it), else what the
        // recorder's reader asked.
        const bool offered = !md("offered_reliability").empty();
        auto rel = md(offered ? "offered_reliability" : "reliability") == "reliable" ? bus::Reliability::kReliable
                                                                                     : bus::Reliability::kBestEffort;
        auto dur = md(offered ? "offered_durability" : "durability") == "transient_local"
                       ? bus::Durability::kTransientLocal
                       : bus::Durability::kVolatile;
        // An older recording of a system topic: its player offers at least what the system's
        // writers offer: the recorder reads the streams the monitor analyses volatile, their
        // writers keep a reliable history (stream_kept), and a monitor asking for it matches no
        // writer that offers less.
        if (!offered && part.qos().topics().count(ch.topic)) {
          const auto& w = part.qos().profile_for_topic(ch.topic);
          if (w.reliability == bus::Reliability::kReliable) rel = w.reliability;
          if (w.durability == bus::Durability::kTransientLocal) dur = w.durability;
        }
        auto q = bus::tool_qos(part.qos(), ch.topic, rel, dur);
        // The recorded history too (the recorder's: at least 1000 deep). A reliable keep-last
        // writer drops what its readers have not acknowledged beyond its depth: with the
        // profile's 4 a reader that fell a few samples behind (a loaded monitor) would lose steps.
        if (md("history") == "keep_all") {
          q.history = bus::HistoryKind::kKeepAll;
        } else if (const std::string d = md("depth"); !d.empty()) {
          try {
            q.depth = std::max(q.depth, std::stoi(d));
          } catch (const std::exception&) {
            // not a number: the profile's depth
          }
        }
        q.durability_service_depth = std::max(q.durability_service_depth, q.depth);
        // The deadline the recorded writers offered: a system reader of a realtime stream asks
        // for one (30 ms) and matches no writer that offers none. Older recordings: the system
        // profile's. (Offering one is only a promise: every reader that asks less matches too.)
        if (const auto d = bus::parse_duration(md("offered_deadline"))) {
          q.deadline = *d;
        } else if (part.qos().topics().count(ch.topic)) {
          q.deadline = std::min(q.deadline, part.qos().profile_for_topic(ch.topic).deadline);
        }
        p->writer = part.create_writer({ch.topic, type}, q, [&waker](const bus::Event&) { waker.notify(); });
      }
      // Another layout than this build's: the recording's layout hash (files since 2026-12-24),
      // else its schema's struct definition against this build's whole IDL (types::idl_text).
      if (!p->other_layout) {
        bool other = false;
        if (const std::string h = md("layout_hash"); !h.empty()) {
          other = h != layout_hash_text(type->layout_hash);
        } else if (auto sc = reader->schemas().find(ch.schema_id); sc != reader->schemas().end()) {
          const std::string recorded = struct_layout(sc->second.data, tname);
          other = !recorded.empty() && recorded != struct_layout(types::idl_text(), tname);
        }
        if (other) {
          p->other_layout = true;
          say(ch.topic + ": the recording's " + tname +
              " has another layout than this build's (the IDL changed since it was recorded): its samples will "
              "not decode; play the file with the build that recorded it");
        }
      }
      by_channel[entry.first] = p.get();
    }
    if (by_channel.empty()) throw bus::ConfigError("play: no playable topic in " + opt.file);
  }
};

Player::Player(PlayerOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->opt = std::move(options);
  if (!(impl_->opt.rate > 0)) throw bus::ConfigError("--rate must be > 0");
  try {
    impl_->reader.emplace(impl_->opt.file);
  } catch (const Error& e) {
    throw bus::ConfigError(e.what());
  }
  if (impl_->reader->truncated()) {
    impl_->say(impl_->opt.file + " is cut short (" + impl_->reader->truncation()->reason +
               "): playing what was recovered");
  }
}

Player::~Player() = default;

PlaySummary Player::play(bus::Participant& part, bus::Waker& waker) {
  Impl& m = *impl_;
  m.make_writers(part, waker);
  const PlayerOptions& a = m.opt;

  // Bounded wait for every writer to match a reader (a player nobody hears is useless).
  const auto wait_end = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.wait_readers_s * 1000));
  auto all_matched = [&] {
    return std::all_of(m.by_topic.begin(), m.by_topic.end(),
                       [](const auto& kv) { return kv.second->writer->matched_count() > 0; });
  };
  while (!all_matched() && Clock::now() < wait_end && !m.stopped()) {
    waker.wait_until(std::min(wait_end, Clock::now() + 100ms));
  }
  for (const auto& [t, p] : m.by_topic) {
    if (p->writer->matched_count() == 0) m.say("no reader of " + t + " yet");
  }

  const auto& st = m.reader->statistics();
  const std::uint64_t bag_start = st.message_start_time;
  const std::uint64_t from = bag_start + static_cast<std::uint64_t>(a.start_s * 1e9);
  const std::uint64_t to =
      a.end_s > 0 ? bag_start + static_cast<std::uint64_t>(a.end_s * 1e9) : std::numeric_limits<std::uint64_t>::max();
  PlaySummary s;
  // A progress line every 5 s of wall time (progress_every; a long recording played at its rate was silent for
  // minutes): recording time reached of the span selected, messages so far.
  const double span_s = (std::min<std::uint64_t>(to, std::max(st.message_end_time, from)) - from) / 1e9;
  auto next_progress = Clock::now() + a.progress_every;
  do {
    ++s.rounds;
    bool first = true;
    std::uint64_t t0 = 0;
    Clock::time_point wall0;
    m.reader->for_each_message([&](const MessageView& msg) {
      if (m.stopped()) return false;
      if (msg.log_time < from) return true;
      if (msg.log_time > to) return false;
      auto it = m.by_channel.find(msg.channel_id);
      if (it == m.by_channel.end()) return true;
      if (first) {
        first = false;
        t0 = msg.log_time;
        wall0 = Clock::now();
      }
      const auto due =
          wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(static_cast<double>(msg.log_time - t0) / a.rate));
      while (Clock::now() < due && !m.stopped()) waker.wait_until(due);
      if (m.stopped()) return false;
      Played& p = *it->second;
      if (!p.type->deserialize(reinterpret_cast<const std::uint8_t*>(msg.data.data()), msg.data.size(), p.sample)) {
        ++p.undecodable;
        return true;
      }
      if (p.writer->write(p.sample)) {
        ++p.count;
        ++s.played;
      } else {
        ++p.refused;
      }
      if (Clock::now() >= next_progress) {
        next_progress = Clock::now() + a.progress_every;
        char line[160];
        std::snprintf(line, sizeof line, "round %d, %.1f of %.1f s of the recording, %llu message(s) played", s.rounds,
                      (msg.log_time - from) / 1e9, span_s, static_cast<unsigned long long>(s.played));
        m.say(line);
      }
      return true;
    });
  } while (a.loop && !m.stopped());
  // What was written reaches the reliable readers before the writers go.
  for (const auto& [t, p] : m.by_topic) (void)p->writer->wait_for_acks(std::chrono::seconds(2));

  for (const auto& [t, p] : m.by_topic) {
    s.topics.push_back({t, p->count, p->undecodable, p->refused});
    s.undecodable += p->undecodable;
  }
  s.problems = m.reader->problems();
  s.truncated = m.reader->truncated();
  if (s.truncated) {
    s.truncated_at = m.reader->truncation()->offset;
    s.truncation = m.reader->truncation()->reason;
  }
  return s;
}

}  // namespace marc::record
