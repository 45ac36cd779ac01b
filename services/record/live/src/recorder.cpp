#include "marc/record/recorder.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <map>
#include <set>
#include <span>

#include <nlohmann/json.hpp>

#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"
#include "marc/record/info.hpp"
#include "marc/record/player.hpp"

namespace marc::record {

namespace {

using namespace std::chrono_literals;

const types::TypeEntry* type_for(const std::string& topic, const std::string& discovered_type) {
  const auto* t = topics::system_type(topic);
  return t ? t : types::find_type(discovered_type);
}

std::string join(const std::set<std::string>& s) {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : ",") + x;
  return out;
}

// One recorded topic. Events arrive on the vendor's listener thread: atomics only there.
struct Recorded {
  std::string topic;
  const types::TypeEntry* type = nullptr;
  bus::QosProfile qos;
  std::uint16_t channel = 0;  // 0: no channel yet (a reader made up front, no writer seen)
  bool upfront = false;       // its reader was made before any writer was discovered
  std::uint32_t sequence = 0;
  std::uint64_t count = 0, invalid = 0, unserialisable = 0;
  std::atomic<std::int64_t> lost{0}, rejected{0};
  // A best-effort topic's second reader made up front (best-effort: it matches every writer),
  // kept instead of `reader` if a writer turns out best-effort; its listener counts apart.
  std::unique_ptr<bus::RawReader> alt;
  bus::QosProfile alt_qos;
  std::atomic<std::int64_t> alt_lost{0}, alt_rejected{0};
  bool alt_kept = false;
  std::set<std::string> writers, vendors;
  // Stamp.step gaps: known once the first samples show the CDR body starts with the Stamp.
  int stamp_first = -1;  // -1 unknown (checking), 0 no, 1 yes
  int stamp_checks = 0;
  std::map<bus::Guid, std::uint64_t> last_step;
  std::map<std::uint64_t, std::uint64_t> step_deltas;  // delta -> times seen
  std::unique_ptr<bus::RawReader> reader;
  void* sample = nullptr;
  bool derives = false;  // a source of RecorderOptions::derived
  ~Recorded() {
    reader.reset();
    alt.reset();
    if (sample) type->destroy(sample);
  }

  // Whether the stream's steps advance by a regular stride (enough samples told it).
  bool strided() const {
    std::uint64_t n = 0;
    for (const auto& [d, c] : step_deltas) n += c;
    return stamp_first == 1 && n >= 10;
  }
  // Samples missing from a stream whose steps advance by a regular stride (the most frequent
  // positive step delta): a delta of k strides means k-1 samples not received.
  std::uint64_t step_gaps() const {
    std::uint64_t stride = 0, best = 0;
    if (!strided()) return 0;
    for (const auto& [d, c] : step_deltas) {
      if (c > best) best = c, stride = d;
    }
    std::uint64_t gaps = 0;
    for (const auto& [d, c] : step_deltas) {
      if (d > stride) gaps += c * (d / stride - 1);
    }
    return gaps;
  }
  // The samples missing from the file. A strided stream: its step gaps, exact per writer between
  // its first and last sample in the file. The vendors' SAMPLE_LOST / SAMPLE_REJECTED are the
  // same samples counted again (Fast DDS reports a gap both ways, starved or not; Cyclone reports
  // neither for a reliable reader), plus, on Fast DDS, sequence numbers a writer sent before the
  // match: not added. Any other topic: the vendor's counts.
  std::int64_t missing() const {
    if (strided()) return static_cast<std::int64_t>(step_gaps());
    return vendor_lost() + vendor_rejected();
  }
  std::int64_t vendor_lost() const { return alt_kept ? alt_lost.load() : lost.load(); }
  std::int64_t vendor_rejected() const { return alt_kept ? alt_rejected.load() : rejected.load(); }
};

// McapWriter or SplittingWriter behind one face; with no file name, none (ids counted here).
class Sink {
 public:
  Sink(const std::string& out, const SplitOptions& split, const WriterOptions& w)
      : none_(out.empty()), split_on_(!none_ && (split.max_bytes || split.max_duration_ns)) {
    if (none_) return;
    if (split_on_) {
      split_ = std::make_unique<SplittingWriter>(out, split, w);
    } else {
      single_.open(out, w);
    }
  }
  std::uint16_t add_schema(const std::string& name, const std::string& data, const std::string& encoding = "omgidl") {
    if (none_) return ++schemas_;
    return split_on_ ? split_->add_schema(name, encoding, data) : single_.add_schema(name, encoding, data);
  }
  std::uint16_t add_channel(std::uint16_t schema, const std::string& topic, StringMap md,
                            const std::string& encoding = "cdr") {
    if (none_) return ++channels_;
    return split_on_ ? split_->add_channel(schema, topic, encoding, std::move(md))
                     : single_.add_channel(schema, topic, encoding, std::move(md));
  }
  void write(std::uint16_t ch, std::uint32_t seq, std::uint64_t log, std::uint64_t pub,
             const std::vector<std::uint8_t>& data) {
    if (none_) return;
    const std::span<const std::byte> d(reinterpret_cast<const std::byte*>(data.data()), data.size());
    if (split_on_) {
      split_->write(ch, seq, log, pub, d);
    } else {
      single_.write(ch, seq, log, pub, d);
    }
  }
  // `meta` is called for every file just before it is finished.
  void on_close(std::function<void(McapWriter&)> meta) {
    meta_ = meta;
    if (split_on_) split_->on_close(std::move(meta));
  }
  void close() {
    if (none_) return;
    if (split_on_) {
      split_->close();
    } else {
      if (meta_) meta_(single_);
      single_.close();
    }
  }
  std::vector<std::string> files() const {
    if (none_) return {};
    if (!split_on_) return {single_.path().string()};
    std::vector<std::string> f;
    for (const auto& p : split_->files()) f.push_back(p.string());
    return f;
  }

 private:
  bool none_;
  bool split_on_;
  std::uint16_t schemas_ = 0, channels_ = 0;  // without a file
  McapWriter single_;
  std::unique_ptr<SplittingWriter> split_;
  std::function<void(McapWriter&)> meta_;
};

}  // namespace

struct Recorder::Impl {
  Impl(bus::Participant& p, RecorderOptions o, bus::Waker* w)
      : part(p),
        opt(std::move(o)),
        waker(w),
        sink(opt.out, opt.split, opt.writer),
        own_vendor(bus::to_string(p.vendor())),
        started(format_time(static_cast<std::uint64_t>(bus::now_ns()))) {}

  bus::Participant& part;
  RecorderOptions opt;
  bus::Waker* waker;
  Sink sink;
  const std::string own_vendor;
  const std::string started;
  // A reader matched a writer: discover at once (a reader made up front has no channel until
  // its topic's writers are known; its samples wait in its history meanwhile). Declared before
  // the readers: they may call back until they are gone.
  std::atomic<bool> matched{false};
  std::map<std::string, std::unique_ptr<Recorded>> recs;
  std::map<std::string, std::uint16_t> schemas;
  std::set<std::string> unknown_types;
  std::vector<std::uint8_t> buf;
  // RecorderOptions::derived: their channels (made once, with the first source's) and sequences.
  std::vector<std::uint16_t> derived_channels;
  std::vector<std::uint32_t> derived_sequence;
  std::vector<std::uint8_t> derived_buf;
  Clock::time_point last_discovery{};
  bool finished = false;

  void say(const std::string& line) const {
    if (opt.say) opt.say(line);
  }
  bool wanted(const std::string& topic) const {
    if (topic.rfind("DCPS", 0) == 0) return false;
    if (opt.include && !std::regex_search(topic, *opt.include)) return false;
    if (opt.exclude && std::regex_search(topic, *opt.exclude)) return false;
    return true;
  }

  // The reader of `r` (alt: its second, best-effort reader) with these policies.
  void make_reader(Recorded& r, bus::Reliability rel, bus::Durability dur, bus::Duration deadline, bool alt = false) {
    auto& reader = alt ? r.alt : r.reader;
    auto& qos = alt ? r.alt_qos : r.qos;
    reader.reset();
    qos = bus::tool_qos(part.qos(), r.topic, rel, dur, deadline);
    // Room for bursts (lockstep runs as fast as the loop closes): the loop takes every 200 ms
    // at worst, and is woken on every sample.
    if (qos.history == bus::HistoryKind::kKeepLast) qos.depth = std::max(qos.depth, 1000);
    if (!r.sample) r.sample = r.type->create();
    Recorded* raw = &r;
    bus::ReaderHooks hooks;
    hooks.waker = waker;
    hooks.on_event = [this, raw, alt](const bus::Event& ev) {
      if (ev.kind == bus::EventKind::kSampleLost) {
        (alt ? raw->alt_lost : raw->lost).store(ev.total);
      } else if (ev.kind == bus::EventKind::kSampleRejected) {
        (alt ? raw->alt_rejected : raw->rejected).store(ev.total);
      } else if (ev.kind == bus::EventKind::kSubscriptionMatched) {
        matched.store(true);
      } else if (ev.kind == bus::EventKind::kIncompatibleQos && raw->channel) {
        say("a writer of " + raw->topic + " has incompatible QoS (" + ev.detail + ")");
      }
    };
    reader = part.create_reader({r.topic, r.type}, qos, std::move(hooks));
  }

  // Every system topic the selection takes gets its reader now, before any writer is known:
  // reliable (a lockstep system's streams, the state and event topics) with the durability of
  // its profile, so a recorder started before the system has the first samples too (a reader
  // made on discovery matches only after the writers have been announced, polled and matched:
  // a lockstep run was 135 to 284 steps further by then, docs/recording.md §9). A topic whose
  // profile is best-effort (the streams of a realtime system; a lockstep one makes them
  // reliable) gets a best-effort reader too: on discovery the one that fits the writers stays.
  // A topic whose writers offer less than both gets a new reader then, as any other topic.
  // Cyclone DDS only: Fast DDS readers made before a Cyclone participant is discovered are
  // matched on our side but, in 8 of 30 lockstep runs, Cyclone's writers never sent them
  // anything during the mission (all topics but one empty; docs/recording.md §7). A Fast DDS
  // recorder makes its readers on discovery, and missed at most step 0 that way.
  void make_upfront_readers() {
    if (part.vendor() != bus::Vendor::kCycloneDds) return;
    for (const auto& t : topics::all()) {
      const std::string name(t.name);
      if (!wanted(name)) continue;
      const auto* type = types::find_type(t.type);
      if (!type) continue;
      auto r = std::make_unique<Recorded>();
      r->topic = name;
      r->type = type;
      r->upfront = true;
      const auto dur = part.qos().topics().count(name) ? part.qos().reader_profile_for_topic(name).durability
                                                       : bus::Durability::kVolatile;
      // The reliable reader for a lockstep system's writers (they offer no deadline), the
      // best-effort twin for a realtime one's (the profile's deadline: on an EXCLUSIVE topic what
      // passes a dead owner's wheel on).
      make_reader(*r, bus::Reliability::kReliable, dur, bus::kInfinite);
      if (part.qos().topics().count(name) &&
          part.qos().profile_for_topic(name).reliability == bus::Reliability::kBestEffort) {
        make_reader(*r, bus::Reliability::kBestEffort, dur, part.qos().profile_for_topic(name).deadline, true);
      }
      recs.emplace(name, std::move(r));
    }
  }

  void discover() {
    const auto eps = part.discovered_endpoints();
    for (const auto& e : eps) {
      if (!e.is_writer || !wanted(e.topic)) continue;
      auto it = recs.find(e.topic);
      if (it != recs.end() && it->second->channel) {
        it->second->writers.insert(e.guid.str());
        it->second->vendors.insert(e.vendor);
        continue;
      }
      const auto* type = it != recs.end() ? it->second->type : type_for(e.topic, e.type);
      if (!type) {
        if (unknown_types.insert(e.topic).second) {
          say("topic " + e.topic + " has type '" + e.type + "', not an IDL type of this build: not recorded");
        }
        continue;
      }
      // The weakest policies every discovered writer offers: all of them match, and a
      // TRANSIENT_LOCAL topic's history comes to us when they all keep it.
      const bus::Offered offered = bus::weakest_offered(eps, e.topic);
      // A system topic's history only where its plain readers ask for it: the streams' writers keep
      // 64 steps for the monitor (stream_kept), and that history, delivered beside the live steps,
      // put steps out of order in a Fast DDS recording.
      const auto rel = offered.reliability;
      const auto dur = part.qos().topics().count(e.topic) &&
                               part.qos().reader_profile_for_topic(e.topic).durability == bus::Durability::kVolatile
                           ? bus::Durability::kVolatile
                           : offered.durability;
      const bool all_reliable = rel == bus::Reliability::kReliable;
      const bool all_durable = dur == bus::Durability::kTransientLocal;
      if (it == recs.end()) {
        auto r = std::make_unique<Recorded>();
        r->topic = e.topic;
        r->type = type;
        make_reader(*r, rel, dur, offered.deadline);
        it = recs.emplace(e.topic, std::move(r)).first;
      } else if (it->second->alt) {
        // Made up front with a best-effort twin: keep the reliable reader if every writer is
        // reliable, else the best-effort one (it matched them all from the start). What the
        // other one holds is the same samples again.
        Recorded& r = *it->second;
        if (!all_reliable) {
          r.reader = std::move(r.alt);
          r.qos = r.alt_qos;
          r.alt_kept = true;
        }
        r.alt.reset();
      }
      if ((it->second->qos.reliability == bus::Reliability::kReliable && !all_reliable) ||
          (it->second->qos.durability == bus::Durability::kTransientLocal && !all_durable)) {
        // The reader made up front asks more than a writer offers: it does not match that
        // writer. One that asks what they all offer replaces it.
        it->second->upfront = false;
        it->second->alt_kept = false;
        make_reader(*it->second, rel, dur, offered.deadline);
      }
      Recorded* r = it->second.get();
      r->writers = offered.guids;
      r->vendors = offered.vendors;
      const std::string tname(type->name);
      auto s = schemas.find(tname);
      if (s == schemas.end()) s = schemas.emplace(tname, sink.add_schema(tname, std::string(type->schema_idl))).first;
      const auto rel_name = [](bus::Reliability x) { return std::string(bus::reliability_name(x)); };
      const auto dur_name = [](bus::Durability x) { return std::string(bus::durability_name(x)); };
      StringMap md{
          {"type", tname},
          {"qos", r->qos.name},
          {"reliability", rel_name(r->qos.reliability)},
          {"durability", dur_name(r->qos.durability)},
          {"history", r->qos.history == bus::HistoryKind::kKeepAll ? "keep_all" : "keep_last"},
          {"depth", std::to_string(r->qos.depth)},
          {"ownership", r->qos.ownership == bus::Ownership::kExclusive ? "exclusive" : "shared"},
          {"vendor", join(r->vendors)},
          {"writers", join(r->writers)},
          {"recorder_vendor", own_vendor},
          // What every discovered writer offers (the weakest of them), which is what `marc play`
          // offers again; "reliability"/"durability" above are this recorder's reader.
          {"offered_reliability", rel_name(offered.reliability)},
          {"offered_durability", dur_name(offered.durability)},
          {"offered_deadline", bus::format_duration(offered.deadline)},
          // The schema's layout (TypeEntry::layout_hash): what `marc play` compares with its build's.
          {"layout_hash", layout_hash_text(type->layout_hash)},
      };
      r->channel = sink.add_channel(s->second, e.topic, md);
      if (opt.tap.on_channel) opt.tap.on_channel({r->channel, e.topic, tname, std::string(type->schema_idl), md});
      const auto& dv = opt.derived;
      r->derives = dv.derive && std::find(dv.sources.begin(), dv.sources.end(), e.topic) != dv.sources.end();
      if (r->derives && derived_channels.empty()) {
        for (const auto& c : dv.channels) {
          const std::uint16_t sid = sink.add_schema(c.schema_name, c.schema, c.schema_encoding);
          StringMap dmd{{"derived", "true"}};
          derived_channels.push_back(sink.add_channel(sid, c.topic, dmd, c.message_encoding));
          if (opt.tap.on_channel) {
            opt.tap.on_channel({derived_channels.back(), c.topic, c.schema_name, c.schema, std::move(dmd),
                                c.message_encoding, c.schema_encoding, true});
          }
          say("recording " + c.topic + " (" + c.schema_name + ", " + c.message_encoding + ", derived)");
        }
        derived_sequence.assign(derived_channels.size(), 0);
      }
      say("recording " + e.topic + " (" + tname + ", " + rel_name(r->qos.reliability) + ", " +
          dur_name(r->qos.durability) + ", writers: " + join(r->vendors) +
          (r->upfront ? "; reader since the start" : "") + ")");
    }
  }

  void drain(Recorded& r) {
    if (!r.channel) return;  // no writer discovered yet: its samples wait in the reader
    bus::SampleInfo info;
    while (r.reader->take(r.sample, info)) {
      if (!info.valid_data) continue;
      if (!r.type->serialize(r.sample, buf)) {
        ++r.unserialisable;
        continue;
      }
      if (!r.type->validate(r.sample, nullptr)) ++r.invalid;  // recorded anyway: it was sent
      const auto log = info.reception_timestamp_ns > 0 ? info.reception_timestamp_ns : bus::now_ns();
      const auto pub = info.source_timestamp_ns > 0 ? info.source_timestamp_ns : log;
      sink.write(r.channel, ++r.sequence, static_cast<std::uint64_t>(log), static_cast<std::uint64_t>(pub), buf);
      if (opt.tap.on_message) opt.tap.on_message(r.channel, static_cast<std::uint64_t>(log), buf);
      if (r.derives) {
        for (const auto& [k, payload] : opt.derived.derive(r.topic, r.sample, static_cast<std::uint64_t>(log))) {
          if (k >= derived_channels.size()) continue;
          derived_buf.assign(payload.begin(), payload.end());
          sink.write(derived_channels[k], ++derived_sequence[k], static_cast<std::uint64_t>(log),
                     static_cast<std::uint64_t>(log), derived_buf);
          if (opt.tap.on_message) opt.tap.on_message(derived_channels[k], static_cast<std::uint64_t>(log), derived_buf);
        }
      }
      // The first message of a channel: what is recorded now flows (a writer matched, not only
      // discovered), the moment a script waits for before it starts a lockstep mission.
      if (++r.count == 1) say("first message of " + r.topic);
      // XCDR1 @final: a type whose first member is the Stamp has step at body offset 0. Told
      // from the first samples (one alone may match by chance, e.g. all zero bytes).
      if (r.stamp_first < 0) {
        const auto j = r.type->to_json(r.sample);
        std::uint64_t step = 0;
        if (buf.size() >= 12) std::memcpy(&step, buf.data() + 4, 8);
        const bool match = buf.size() >= 12 && j.is_object() && j.contains("stamp") && j["stamp"].is_object() &&
                           j["stamp"].contains("step") && j["stamp"]["step"].get<std::uint64_t>() == step;
        if (!match) {
          r.stamp_first = 0;
          r.step_deltas.clear();
          r.last_step.clear();
        } else if (++r.stamp_checks >= 32) {
          r.stamp_first = 1;
        }
      }
      if (r.stamp_first != 0) {
        std::uint64_t step = 0;
        std::memcpy(&step, buf.data() + 4, 8);
        auto [it, first] = r.last_step.try_emplace(info.writer, step);
        if (!first) {
          if (step > it->second) ++r.step_deltas[step - it->second];
          it->second = step;
        }
      }
    }
  }

  void write_metadata(McapWriter& w) {
    Metadata lost{"marc.lost_samples", {}};
    Metadata sources{"marc.loss_sources", {}};
    Metadata writers{"marc.writers", {}};
    for (const auto& [t, r] : recs) {
      if (!r->channel) continue;
      lost.entries[t] = std::to_string(r->missing());
      sources.entries[t] = "sample_lost " + std::to_string(r->vendor_lost()) + ", sample_rejected " +
                           std::to_string(r->vendor_rejected()) + ", step_gaps " +
                           (r->strided() ? std::to_string(r->step_gaps()) : std::string("-"));
      writers.entries[t] = join(r->writers);
    }
    w.write_metadata(lost);
    w.write_metadata(sources);
    w.write_metadata(writers);
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    w.write_metadata({"marc.recorder",
                      {{"host", host},
                       {"command", opt.command},
                       {"vendor", own_vendor},
                       {"domain", std::to_string(part.domain())},
                       {"qos_file", part.qos().origin()},
                       {"start", started}}});
  }
};

Recorder::Recorder(bus::Participant& part, RecorderOptions options, bus::Waker* waker)
    : impl_(std::make_unique<Impl>(part, std::move(options), waker)) {
  impl_->sink.on_close([this](McapWriter& w) { impl_->write_metadata(w); });
  impl_->make_upfront_readers();
}

Recorder::~Recorder() {
  if (impl_ && !impl_->finished) {
    try {
      (void)finish();
    } catch (...) {
      // a destructor does not throw; finish() is where a caller sees the error
    }
  }
}

Recorder::Clock::time_point Recorder::poll() {
  Impl& m = *impl_;
  if (Clock::now() - m.last_discovery >= 200ms || m.matched.exchange(false)) {
    m.discover();
    m.last_discovery = Clock::now();
  }
  for (auto& [t, r] : m.recs) m.drain(*r);
  return m.last_discovery + 200ms;
}

RecordSummary Recorder::finish() {
  Impl& m = *impl_;
  RecordSummary s;
  if (m.finished) return s;
  m.finished = true;
  m.discover();
  for (auto& [t, r] : m.recs) m.drain(*r);
  m.sink.close();
  for (const auto& [t, r] : m.recs) {
    if (!r->channel) continue;
    s.messages += r->count;
    s.topics.push_back({t, std::string(r->type->name), r->count, r->vendor_lost() + r->vendor_rejected(),
                        r->step_gaps(), r->missing(), r->unserialisable, r->invalid});
  }
  s.files = m.sink.files();
  return s;
}

}  // namespace marc::record
