// marc record | bag info | play: DDS traffic to MCAP files and back (docs/recording.md).
//
//   record: one reader per topic: made at start for the system's topics (topics::all()),
//           on discovery for the others or when the writers offer less (QoS matched to its
//           writers); every sample re-serialised to XCDR1 with its TypeEntry and written with
//           receive / source time.
//   bag info: marc::record::info() of a file.
//   play:   every message republished on its topic with the recorded type and QoS, with the
//           original log-time spacing scaled by --rate.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "marc/base/cli.hpp"
#include "marc/base/text_file.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"
#include "marc/record/info.hpp"
#include "marc/record/reader.hpp"
#include "marc/record/writer.hpp"

namespace marc::cli {

// services/marc/embed_idl.cmake: idl/*.idl as one self-contained IDL document.
std::string_view schema_idl_text();

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const types::TypeEntry* type_for(const std::string& topic, const std::string& discovered_type) {
  const auto* t = topics::system_type(topic);
  return t ? t : types::find_type(discovered_type);
}

using bus::tool_qos;

std::string join(const std::set<std::string>& s, const char* sep = ",") {
  std::string out;
  for (const auto& x : s) out += (out.empty() ? "" : sep) + x;
  return out;
}

std::string command_line() {
  std::string s, all;
  if (FILE* f = std::fopen("/proc/self/cmdline", "rb")) {
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    std::fclose(f);
    all.assign(buf, n);
  }
  for (char c : all) s += c == '\0' ? ' ' : c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// ================================================================= record
struct RecordArgs {
  std::string out = "marc.mcap";
  std::string json;  // --json FILE: the final table
  std::string topics, exclude;
  std::string compression = "zstd";
  std::size_t chunk_size = 1024 * 1024;
  double split_size_mb = 0, split_duration_s = 0, duration_s = 0;
};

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
  // Stamp.step gaps: known once the first sample shows the CDR body starts with the Stamp.
  int stamp_first = -1;  // -1 unknown (checking), 0 no, 1 yes
  int stamp_checks = 0;
  std::map<bus::Guid, std::uint64_t> last_step;
  std::map<std::uint64_t, std::uint64_t> step_deltas;  // delta -> times seen
  std::unique_ptr<bus::RawReader> reader;
  void* sample = nullptr;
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

// McapWriter or SplittingWriter behind one face.
class Sink {
 public:
  Sink(const std::string& out, const record::SplitOptions& split, const record::WriterOptions& w)
      : split_on_(split.max_bytes || split.max_duration_ns) {
    if (split_on_) {
      split_ = std::make_unique<record::SplittingWriter>(out, split, w);
    } else {
      single_.open(out, w);
    }
  }
  std::uint16_t add_schema(const std::string& name, const std::string& data) {
    return split_on_ ? split_->add_schema(name, "omgidl", data) : single_.add_schema(name, "omgidl", data);
  }
  std::uint16_t add_channel(std::uint16_t schema, const std::string& topic, record::StringMap md) {
    return split_on_ ? split_->add_channel(schema, topic, "cdr", std::move(md))
                     : single_.add_channel(schema, topic, "cdr", std::move(md));
  }
  void write(std::uint16_t ch, std::uint32_t seq, std::uint64_t log, std::uint64_t pub,
             const std::vector<std::uint8_t>& data) {
    const std::span<const std::byte> d(reinterpret_cast<const std::byte*>(data.data()), data.size());
    if (split_on_) {
      split_->write(ch, seq, log, pub, d);
    } else {
      single_.write(ch, seq, log, pub, d);
    }
  }
  // `meta` is called for every file just before it is finished.
  void on_close(std::function<void(record::McapWriter&)> meta) {
    meta_ = meta;
    if (split_on_) split_->on_close(std::move(meta));
  }
  void close() {
    if (split_on_) {
      split_->close();
    } else {
      if (meta_) meta_(single_);
      single_.close();
    }
  }
  std::vector<std::string> files() const {
    if (!split_on_) return {single_.path().string()};
    std::vector<std::string> f;
    for (const auto& p : split_->files()) f.push_back(p.string());
    return f;
  }

 private:
  bool split_on_;
  record::McapWriter single_;
  std::unique_ptr<record::SplittingWriter> split_;
  std::function<void(record::McapWriter&)> meta_;
};

int cmd_record(BusOptions& o, const RecordArgs& a) {
  const auto compression = record::parse_compression(a.compression);
  if (!compression) {
    throw bus::ConfigError("--compression '" + a.compression + "': not one of zstd | lz4 | none");
  }
  std::optional<std::regex> include, exclude;
  try {
    if (!a.topics.empty()) include.emplace(a.topics, std::regex::ECMAScript);
    if (!a.exclude.empty()) exclude.emplace(a.exclude, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw bus::ConfigError(std::string("--topics / --exclude: not a regular expression: ") + e.what());
  }
  service::StopSignal::install();  // before the participant: DDS threads inherit the mask
  auto part = o.connect("marc-record");
  bus::Waker waker;
  service::StopSignal::Scoped stop_wakes(&waker);

  record::WriterOptions wo;
  wo.compression = *compression;
  wo.chunk_size = a.chunk_size;
  record::SplitOptions so;
  so.max_bytes = static_cast<std::uint64_t>(a.split_size_mb * 1024.0 * 1024.0);
  so.max_duration_ns = static_cast<std::uint64_t>(a.split_duration_s * 1e9);
  Sink sink(a.out, so, wo);

  const std::string own_vendor(bus::to_string(part->vendor()));
  const std::string started = record::format_time(static_cast<std::uint64_t>(bus::now_ns()));
  // A reader matched a writer: discover at once (a reader made up front has no channel until
  // its topic's writers are known; its samples wait in its history meanwhile). Declared before
  // the readers: they may call back until they are gone.
  std::atomic<bool> matched{false};
  std::map<std::string, std::unique_ptr<Recorded>> recs;
  std::map<std::string, std::uint16_t> schemas;
  std::set<std::string> unknown_types;

  auto wanted = [&](const std::string& topic) {
    if (topic.rfind("DCPS", 0) == 0) return false;
    if (include && !std::regex_search(topic, *include)) return false;
    if (exclude && std::regex_search(topic, *exclude)) return false;
    return true;
  };

  // The reader of `r` (alt: its second, best-effort reader) with these policies.
  auto make_reader = [&](Recorded& r, bus::Reliability rel, bus::Durability dur, bus::Duration deadline,
                         bool alt = false) {
    auto& reader = alt ? r.alt : r.reader;
    auto& qos = alt ? r.alt_qos : r.qos;
    reader.reset();
    qos = tool_qos(part->qos(), r.topic, rel, dur, deadline);
    // Room for bursts (lockstep runs as fast as the loop closes): the loop takes every 200 ms
    // at worst, and is woken on every sample.
    if (qos.history == bus::HistoryKind::kKeepLast) qos.depth = std::max(qos.depth, 1000);
    if (!r.sample) r.sample = r.type->create();
    Recorded* raw = &r;
    bus::ReaderHooks hooks;
    hooks.waker = &waker;
    hooks.on_event = [raw, alt, &matched](const bus::Event& ev) {
      if (ev.kind == bus::EventKind::kSampleLost) {
        (alt ? raw->alt_lost : raw->lost).store(ev.total);
      } else if (ev.kind == bus::EventKind::kSampleRejected) {
        (alt ? raw->alt_rejected : raw->rejected).store(ev.total);
      } else if (ev.kind == bus::EventKind::kSubscriptionMatched) {
        matched.store(true);
      } else if (ev.kind == bus::EventKind::kIncompatibleQos && raw->channel) {
        std::fprintf(stderr, "marc record: a writer of %s has incompatible QoS (%s)\n",
                     raw->topic.c_str(), ev.detail.c_str());
      }
    };
    reader = part->create_reader({r.topic, r.type}, qos, std::move(hooks));
  };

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
  const bool upfront_readers = part->vendor() == bus::Vendor::kCycloneDds;
  for (const auto& t : topics::all()) {
    const std::string name(t.name);
    if (!upfront_readers || !wanted(name)) continue;
    const auto* type = types::find_type(t.type);
    if (!type) continue;
    auto r = std::make_unique<Recorded>();
    r->topic = name;
    r->type = type;
    r->upfront = true;
    const auto dur = part->qos().topics().count(name) ? part->qos().reader_profile_for_topic(name).durability
                                                      : bus::Durability::kVolatile;
    // The reliable reader for a lockstep system's writers (they offer no deadline), the
    // best-effort twin for a realtime one's (the profile's deadline: on an EXCLUSIVE topic what
    // passes a dead owner's wheel on).
    make_reader(*r, bus::Reliability::kReliable, dur, bus::kInfinite);
    if (part->qos().topics().count(name) &&
        part->qos().profile_for_topic(name).reliability == bus::Reliability::kBestEffort) {
      make_reader(*r, bus::Reliability::kBestEffort, dur, part->qos().profile_for_topic(name).deadline, true);
    }
    recs.emplace(name, std::move(r));
  }

  auto discover = [&] {
    const auto eps = part->discovered_endpoints();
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
          std::fprintf(stderr, "marc record: topic %s has type '%s', not an IDL type of this build: "
                               "not recorded\n", e.topic.c_str(), e.type.c_str());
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
      const auto dur = part->qos().topics().count(e.topic) &&
                               part->qos().reader_profile_for_topic(e.topic).durability == bus::Durability::kVolatile
                           ? bus::Durability::kVolatile
                           : offered.durability;
      const bool all_reliable = rel == bus::Reliability::kReliable;
      const bool all_durable = dur == bus::Durability::kTransientLocal;
      const std::set<std::string>& writers = offered.guids;
      const std::set<std::string>& vendors = offered.vendors;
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
      r->writers = writers;
      r->vendors = vendors;
      const std::string tname(type->name);
      auto s = schemas.find(tname);
      if (s == schemas.end()) {
        s = schemas.emplace(tname, sink.add_schema(tname, std::string(schema_idl_text()))).first;
      }
      record::StringMap md{
          {"type", tname},
          {"qos", r->qos.name},
          {"reliability", std::string(reliability_name(r->qos.reliability))},
          {"durability", std::string(durability_name(r->qos.durability))},
          {"history", r->qos.history == bus::HistoryKind::kKeepAll ? "keep_all" : "keep_last"},
          {"depth", std::to_string(r->qos.depth)},
          {"ownership", r->qos.ownership == bus::Ownership::kExclusive ? "exclusive" : "shared"},
          {"vendor", join(r->vendors)},
          {"writers", join(r->writers)},
          {"recorder_vendor", own_vendor},
          // What every discovered writer offers (the weakest of them), which is what `marc play`
          // offers again; "reliability"/"durability" above are this recorder's reader.
          {"offered_reliability", std::string(reliability_name(offered.reliability))},
          {"offered_durability", std::string(durability_name(offered.durability))},
          {"offered_deadline", bus::format_duration(offered.deadline)},
      };
      r->channel = sink.add_channel(s->second, e.topic, std::move(md));
      std::fprintf(stderr, "marc record: recording %s (%s, %s, %s, writers: %s%s)\n", e.topic.c_str(),
                   tname.c_str(), std::string(reliability_name(r->qos.reliability)).c_str(),
                   std::string(durability_name(r->qos.durability)).c_str(), join(r->vendors).c_str(),
                   r->upfront ? "; reader since the start" : "");
    }
  };

  std::vector<std::uint8_t> buf;
  auto drain = [&](Recorded& r) {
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
      sink.write(r.channel, ++r.sequence, static_cast<std::uint64_t>(log),
                 static_cast<std::uint64_t>(pub), buf);
      // The first message of a channel: what is recorded now flows (a writer matched, not only
      // discovered), the moment a script waits for before it starts a lockstep mission.
      if (++r.count == 1) std::fprintf(stderr, "marc record: first message of %s\n", r.topic.c_str());
      // XCDR1 @final: a type whose first member is the Stamp has step at body offset 0. Told
      // from the first samples (one alone may match by chance, e.g. all zero bytes).
      if (r.stamp_first < 0) {
        const auto j = r.type->to_json(r.sample);
        std::uint64_t step = 0;
        if (buf.size() >= 12) std::memcpy(&step, buf.data() + 4, 8);
        const bool match = buf.size() >= 12 && j.is_object() && j.contains("stamp") &&
                           j["stamp"].is_object() && j["stamp"].contains("step") &&
                           j["stamp"]["step"].get<std::uint64_t>() == step;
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
  };

  sink.on_close([&](record::McapWriter& w) {
    record::Metadata lost{"marc.lost_samples", {}};
    record::Metadata sources{"marc.loss_sources", {}};
    record::Metadata writers{"marc.writers", {}};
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
                       {"command", command_line()},
                       {"vendor", own_vendor},
                       {"domain", std::to_string(part->domain())},
                       {"qos_file", part->qos().origin()},
                       {"start", started}}});
  });

  const auto start = Clock::now();
  const auto end = a.duration_s > 0 ? start + std::chrono::milliseconds(static_cast<long>(a.duration_s * 1000))
                                    : Clock::time_point::max();
  std::fprintf(stderr, "marc record: domain %d (%s) -> %s\n", part->domain(), own_vendor.c_str(), a.out.c_str());
  auto last_discovery = Clock::time_point{};
  while (!service::StopSignal::requested() && Clock::now() < end) {
    if (Clock::now() - last_discovery >= 200ms || matched.exchange(false)) {
      discover();
      last_discovery = Clock::now();
    }
    for (auto& [t, r] : recs) drain(*r);
    waker.wait_until(std::min(end, last_discovery + 200ms));
  }
  discover();
  for (auto& [t, r] : recs) drain(*r);
  sink.close();

  std::uint64_t total = 0;
  std::size_t topics_recorded = 0;
  nlohmann::json rows = nlohmann::json::array();  // --json
  // LOST: the readers' SAMPLE_LOST + SAMPLE_REJECTED; GAPS: stamp.step gaps; MISSING: what
  // marc.lost_samples says (Recorded::missing()).
  std::printf("%-32s %-34s %9s %6s %6s %7s\n", "TOPIC", "TYPE", "MESSAGES", "LOST", "GAPS", "MISSING");
  for (const auto& [t, r] : recs) {
    if (!r->channel) continue;
    ++topics_recorded;
    total += r->count;
    rows.push_back({{"topic", t}, {"type", std::string(r->type->name)}, {"messages", r->count},
                    {"lost", r->vendor_lost() + r->vendor_rejected()}, {"gaps", r->step_gaps()},
                    {"missing", r->missing()}, {"unserialisable", r->unserialisable}, {"invalid", r->invalid}});
    std::printf("%-32s %-34s %9llu %6lld %6llu %7lld\n", t.c_str(), std::string(r->type->name).c_str(),
                static_cast<unsigned long long>(r->count),
                static_cast<long long>(r->vendor_lost() + r->vendor_rejected()),
                static_cast<unsigned long long>(r->step_gaps()), static_cast<long long>(r->missing()));
    if (r->unserialisable) std::printf("  %llu samples could not be serialised\n",
                                       static_cast<unsigned long long>(r->unserialisable));
    if (r->invalid) std::printf("  %llu samples failed validation (recorded anyway)\n",
                                static_cast<unsigned long long>(r->invalid));
  }
  const double secs = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("recorded %llu messages of %zu topics in %.1f s into", static_cast<unsigned long long>(total),
              topics_recorded, secs);
  for (const auto& f : sink.files()) std::printf(" %s", f.c_str());
  std::printf("%s\n", service::StopSignal::requested() ? " (stopped by a signal)" : "");
  write_text(a.json,
             nlohmann::json{{"domain", part->domain()},
                            {"files", sink.files()},
                            {"messages", total},
                            {"seconds", secs},
                            {"stopped_by_signal", service::StopSignal::requested()},
                            {"topics", rows}}
                 .dump(2),
             "record --json");
  if (total == 0) {  // the job's own failure (exit-code table): the file holds nothing asked for
    std::fprintf(stderr,
                 "marc record: nothing recorded: no sample of the selected topics on domain %d in %.1f s (`marc "
                 "topic list --domain %d` shows what is there; --topics / --exclude select)\n",
                 part->domain(), secs, part->domain());
    return kExitFailed;
  }
  return kExitOk;
}

// ================================================================= bag info
// `marc bag info --json`: what the text says, one object per file and line.
nlohmann::json info_json(const record::BagInfo& b) {
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& t : b.topics) {
    topics.push_back({{"topic", t.topic}, {"type", t.type}, {"encoding", t.message_encoding},
                      {"messages", t.message_count}, {"rate_hz", t.rate_hz}, {"metadata", t.metadata}});
  }
  nlohmann::json metadata = nlohmann::json::object();
  for (const auto& m : b.metadata) metadata[m.name] = m.entries;
  return {{"path", b.path.string()},
          {"size_bytes", b.file_size},
          {"profile", b.profile},
          {"library", b.library},
          {"messages", b.message_count},
          {"start_ns", b.start_time},
          {"end_ns", b.end_time},
          {"duration_s", b.duration_s},
          {"topics", topics},
          {"chunks", b.chunk_count},
          {"chunks_by_compression", b.chunks_by_compression},
          {"compressed_bytes", b.compressed_bytes},
          {"uncompressed_bytes", b.uncompressed_bytes},
          {"compression_ratio", b.compression_ratio},
          {"metadata", metadata},
          {"summary", b.has_summary},
          {"truncated", b.truncated},
          {"truncation", b.truncation},
          {"problems", b.problems}};
}

int cmd_bag_info(const std::vector<std::string>& files, bool json) {
  for (const auto& f : files) {
    try {
      const auto b = record::info(f);
      if (json) {
        std::printf("%s\n", info_json(b).dump().c_str());
      } else {
        std::fputs(record::render_info(b).c_str(), stdout);
      }
    } catch (const record::Error& e) {
      throw bus::ConfigError(e.what());  // exit 2: not a file we can read
    }
  }
  return 0;
}

// ================================================================= play
struct PlayArgs {
  std::string file;
  double rate = 1.0;
  std::string topics;
  double start_s = 0, end_s = 0;
  bool loop = false;
  double wait_readers_s = 5.0;
  std::string json;  // --json FILE: the final table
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

int cmd_play(BusOptions& o, const PlayArgs& a) {
  if (!(a.rate > 0)) throw bus::ConfigError("--rate must be > 0");
  std::optional<std::regex> include;
  try {
    if (!a.topics.empty()) include.emplace(a.topics, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw bus::ConfigError(std::string("--topics: not a regular expression: ") + e.what());
  }
  std::optional<record::McapReader> reader;
  try {
    reader.emplace(a.file);
  } catch (const record::Error& e) {
    throw bus::ConfigError(e.what());
  }
  if (reader->truncated()) {
    std::fprintf(stderr, "marc play: %s is cut short (%s): playing what was recovered\n",
                 a.file.c_str(), reader->truncation()->reason.c_str());
  }
  service::StopSignal::install();
  auto part = o.connect("marc-play");
  bus::Waker waker;
  service::StopSignal::Scoped stop_wakes(&waker);

  std::map<std::string, std::unique_ptr<Played>> by_topic;
  std::map<std::uint16_t, Played*> by_channel;
  std::set<std::string> skipped_topics;
  for (const auto& [id, ch] : reader->channels()) {
    if (include && !std::regex_search(ch.topic, *include)) continue;
    auto md = [&](const char* k) {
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
        std::fprintf(stderr, "marc play: %s (type '%s', encoding '%s') is not playable by this build: "
                             "skipped\n", ch.topic.c_str(), tname.c_str(), ch.message_encoding.c_str());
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
      // writers offer: the recorder reads the streams the monitor analyses volatile, their writers
      // keep a reliable history (stream_kept), and a monitor asking for it matches no writer that
      // offers less.
      if (!offered && part->qos().topics().count(ch.topic)) {
        const auto& w = part->qos().profile_for_topic(ch.topic);
        if (w.reliability == bus::Reliability::kReliable) rel = w.reliability;
        if (w.durability == bus::Durability::kTransientLocal) dur = w.durability;
      }
      auto q = tool_qos(part->qos(), ch.topic, rel, dur);
      // The recorded history too (the recorder's: at least 1000 deep). A reliable keep-last
      // writer drops what its readers have not acknowledged beyond its depth: with the profile's
      // 4 a reader that fell a few samples behind (a loaded monitor) would lose steps.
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
      p->writer = part->create_writer({ch.topic, type}, q, [&waker](const bus::Event&) { waker.notify(); });
    }
    if (auto sc = reader->schemas().find(ch.schema_id); sc != reader->schemas().end() && !p->other_layout) {
      const std::string recorded = struct_layout(sc->second.data, tname);
      if (!recorded.empty() && recorded != struct_layout(schema_idl_text(), tname)) {
        p->other_layout = true;
        std::fprintf(stderr,
                     "marc play: %s: the recording's %s has another layout than this build's (the IDL "
                     "changed since it was recorded): its samples will not decode; play the file with "
                     "the build that recorded it\n",
                     ch.topic.c_str(), tname.c_str());
      }
    }
    by_channel[id] = p.get();
  }
  if (by_channel.empty()) throw bus::ConfigError("play: no playable topic in " + a.file);

  // Bounded wait for every writer to match a reader (a player nobody hears is useless).
  const auto wait_end = Clock::now() + std::chrono::milliseconds(static_cast<long>(a.wait_readers_s * 1000));
  auto all_matched = [&] {
    return std::all_of(by_topic.begin(), by_topic.end(),
                       [](const auto& kv) { return kv.second->writer->matched_count() > 0; });
  };
  while (!all_matched() && Clock::now() < wait_end && !service::StopSignal::requested()) {
    waker.wait_until(std::min(wait_end, Clock::now() + 100ms));
  }
  for (const auto& [t, p] : by_topic) {
    if (p->writer->matched_count() == 0) std::fprintf(stderr, "marc play: no reader of %s yet\n", t.c_str());
  }

  const auto& st = reader->statistics();
  const std::uint64_t bag_start = st.message_start_time;
  const std::uint64_t from = bag_start + static_cast<std::uint64_t>(a.start_s * 1e9);
  const std::uint64_t to = a.end_s > 0 ? bag_start + static_cast<std::uint64_t>(a.end_s * 1e9)
                                       : std::numeric_limits<std::uint64_t>::max();
  std::uint64_t played = 0;
  int round = 0;
  // A progress line on stderr every 5 s of wall time (a long recording played at its rate was
  // silent for minutes): recording time reached of the span selected, messages so far.
  const double span_s = (std::min<std::uint64_t>(to, std::max(st.message_end_time, from)) - from) / 1e9;
  auto next_progress = Clock::now() + 5s;
  do {
    ++round;
    bool first = true;
    std::uint64_t t0 = 0;
    Clock::time_point wall0;
    reader->for_each_message([&](const record::MessageView& m) {
      if (service::StopSignal::requested()) return false;
      if (m.log_time < from) return true;
      if (m.log_time > to) return false;
      auto it = by_channel.find(m.channel_id);
      if (it == by_channel.end()) return true;
      if (first) {
        first = false;
        t0 = m.log_time;
        wall0 = Clock::now();
      }
      const auto due = wall0 + std::chrono::nanoseconds(static_cast<std::int64_t>(
                                   static_cast<double>(m.log_time - t0) / a.rate));
      while (Clock::now() < due && !service::StopSignal::requested()) waker.wait_until(due);
      if (service::StopSignal::requested()) return false;
      Played& p = *it->second;
      if (!p.type->deserialize(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size(), p.sample)) {
        ++p.undecodable;
        return true;
      }
      if (p.writer->write(p.sample)) {
        ++p.count;
        ++played;
      } else {
        ++p.refused;
      }
      if (Clock::now() >= next_progress) {
        next_progress = Clock::now() + 5s;
        std::fprintf(stderr, "marc play: round %d, %.1f of %.1f s of the recording, %llu message(s) played\n", round,
                     (m.log_time - from) / 1e9, span_s, static_cast<unsigned long long>(played));
      }
      return true;
    });
  } while (a.loop && !service::StopSignal::requested());
  // What was written reaches the reliable readers before the writers go.
  for (const auto& [t, p] : by_topic) p->writer->wait_for_acks(std::chrono::seconds(2));

  std::printf("%-32s %9s %11s %8s\n", "TOPIC", "PLAYED", "UNDECODABLE", "REFUSED");
  for (const auto& [t, p] : by_topic) {
    std::printf("%-32s %9llu %11llu %8llu\n", t.c_str(), static_cast<unsigned long long>(p->count),
                static_cast<unsigned long long>(p->undecodable), static_cast<unsigned long long>(p->refused));
  }
  std::printf("played %llu messages of %s (%d round%s)\n", static_cast<unsigned long long>(played),
              a.file.c_str(), round, round == 1 ? "" : "s");
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& [t, p] : by_topic) {
    rows.push_back({{"topic", t}, {"played", p->count}, {"undecodable", p->undecodable}, {"refused", p->refused}});
  }
  write_text(a.json,
             nlohmann::json{{"file", a.file}, {"played", played}, {"rounds", round}, {"topics", rows},
                            {"problems", reader->problems()}, {"truncated", reader->truncated()}}
                 .dump(2),
             "play --json");
  for (const auto& pr : reader->problems()) std::printf("skipped: %s\n", pr.c_str());
  if (reader->truncated()) std::printf("skipped: everything after byte %llu (%s)\n",
                                       static_cast<unsigned long long>(reader->truncation()->offset),
                                       reader->truncation()->reason.c_str());
  std::uint64_t undecodable = 0;
  for (const auto& [t, p] : by_topic) undecodable += p->undecodable;
  if (played == 0 && undecodable > 0) {
    std::fprintf(stderr, "marc play: nothing played: none of the %llu samples selected decodes with this build\n",
                 static_cast<unsigned long long>(undecodable));
    return 1;
  }
  return 0;
}

}  // namespace

void add_record_commands(CLI::App& app, BusOptions& opts, int& exit_code) {
  auto ra = std::make_shared<RecordArgs>();
  auto* rec = app.add_subcommand("record", "record DDS topics of the domain into an MCAP file");
  rec->add_option("--out,-o", ra->out, "the MCAP file (with --split-*: base name of the parts)");
  rec->add_option("--topics", ra->topics, "record only topics matching this regex (searched)");
  rec->add_option("--exclude", ra->exclude, "do not record topics matching this regex");
  rec->add_option("--compression", ra->compression, "chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
  rec->add_option("--chunk-size", ra->chunk_size, "bytes of messages per chunk")->check(CLI::Range(1024, 1 << 30));
  rec->add_option("--split-size", ra->split_size_mb, "start a new file after MB")->check(CLI::NonNegativeNumber);
  rec->add_option("--split-duration", ra->split_duration_s, "start a new file after S seconds")
      ->check(CLI::NonNegativeNumber);
  rec->add_option("--json", ra->json, "also write the final table (per topic: messages, lost, gaps, missing) to FILE");
  rec->add_option("--duration", ra->duration_s, "stop after S seconds (0: on SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  opts.add_to(*rec);
  rec->callback([&opts, &exit_code, ra] { exit_code = cmd_record(opts, *ra); });

  auto files = std::make_shared<std::vector<std::string>>();
  auto* bag = app.add_subcommand("bag", "inspect MCAP recordings");
  bag->require_subcommand(1);
  auto* info = bag->add_subcommand("info", "duration, topics, types, counts, rates, lost samples, compression");
  info->add_option("FILE", *files, "MCAP file(s)")->required();
  auto info_json_flag = std::make_shared<bool>(false);
  info->add_flag("--json", *info_json_flag, "one JSON object per file and line (the same facts as the text)");
  info->callback([&exit_code, files, info_json_flag] { exit_code = cmd_bag_info(*files, *info_json_flag); });

  auto pa = std::make_shared<PlayArgs>();
  auto* play = app.add_subcommand("play", "republish a recording on its topics with the recorded QoS");
  play->add_option("FILE", pa->file, "MCAP file")->required();
  play->add_option("--rate", pa->rate, "speed factor on the recorded timing (2: twice as fast)");
  play->add_option("--topics", pa->topics, "play only topics matching this regex (searched)");
  play->add_option("--start", pa->start_s, "skip the first S seconds of the recording")->check(CLI::NonNegativeNumber);
  play->add_option("--end", pa->end_s, "stop at S seconds into the recording (0: its end)")->check(CLI::NonNegativeNumber);
  play->add_flag("--loop", pa->loop, "play again from the start until stopped");
  play->add_option("--json", pa->json, "also write the final table (per topic: played, undecodable, refused) to FILE");
  play->add_option("--wait-readers", pa->wait_readers_s, "seconds to wait for every topic to have a reader")
      ->check(CLI::NonNegativeNumber);
  opts.add_to(*play);
  play->callback([&opts, &exit_code, pa] { exit_code = cmd_play(opts, *pa); });
}

}  // namespace marc::cli
