// Cyclone DDS 0.10 backend of marc::bus (C API, types from idlc, converted to and from
// fastddsgen's C++ classes by code generated from the same IDL; docs/bus.md says why).
//
// Interop rules applied here: XCDR1 data representation only (never XCDR2: a one-sided match
// with Fast DDS), durability_service history depth set from the profile (Cyclone defaults to
// 1), one pinned interface, unicast peers with ParticipantIndex auto when multicast is off.
//
// Malformed samples: Cyclone decodes (normalizes) every sample on its receive thread and drops
// one it cannot decode before any reader sees it, saying so only in a log line. A process-wide
// log sink (LogSink below) counts those lines per topic (and writer) as each reader's
// `undecodable` and reports them as kInvalidSample; it also rate-limits what Cyclone writes to
// stderr (a 500 datagram/s flood of bad samples made 400-590 lines per process per 10 s).
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsrt/endian.h>
#include <dds/version.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "../src/backends.hpp"
#include "cyclone_convert.hpp"

namespace marc::bus::cyclone {
namespace {

void check(dds_return_t rc, const std::string& what) {
  if (rc < 0) {
    throw std::runtime_error("Cyclone DDS: " + what + ": " + dds_strretcode(rc));
  }
}

dds_duration_t to_cy(Duration d) { return d == kInfinite ? DDS_INFINITY : d.count(); }
Duration from_cy(dds_duration_t d) { return d == DDS_INFINITY ? kInfinite : Duration(d); }

Guid to_guid(const dds_guid_t& g) {
  Guid out;
  std::copy(g.v, g.v + 16, out.bytes.begin());
  return out;
}

struct QosHandle {
  dds_qos_t* q = dds_create_qos();
  ~QosHandle() { dds_delete_qos(q); }
  QosHandle() = default;
  QosHandle(const QosHandle&) = delete;
  QosHandle& operator=(const QosHandle&) = delete;
};

void apply(const QosProfile& p, dds_qos_t* q, bool writer) {
  dds_qset_reliability(q,
                       p.reliability == Reliability::kReliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                       to_cy(p.max_blocking_time));
  dds_qset_durability(
      q, p.durability == Durability::kTransientLocal ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
  const dds_history_kind_t hk = p.history == HistoryKind::kKeepAll ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST;
  dds_qset_history(q, hk, p.depth);
  if (writer) {
    dds_qset_durability_service(q, 0, hk, p.durability_service_depth, p.max_samples, p.max_instances,
                                p.max_samples_per_instance);
    dds_qset_ownership_strength(q, p.ownership_strength);
  }
  dds_qset_deadline(q, to_cy(p.deadline));
  dds_qset_liveliness(q,
                      p.liveliness == LivelinessKind::kAutomatic             ? DDS_LIVELINESS_AUTOMATIC
                      : p.liveliness == LivelinessKind::kManualByParticipant ? DDS_LIVELINESS_MANUAL_BY_PARTICIPANT
                                                                             : DDS_LIVELINESS_MANUAL_BY_TOPIC,
                      to_cy(p.liveliness_lease));
  dds_qset_ownership(q, p.ownership == Ownership::kExclusive ? DDS_OWNERSHIP_EXCLUSIVE : DDS_OWNERSHIP_SHARED);
  dds_qset_latency_budget(q, to_cy(p.latency_budget));
  dds_qset_lifespan(q, to_cy(p.lifespan));
  dds_qset_resource_limits(q, p.max_samples, p.max_instances, p.max_samples_per_instance);
  const dds_data_representation_id_t rep = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &rep);
}

QosProfile read_back(dds_entity_t e, const std::string& name, bool writer) {
  QosHandle h;
  check(dds_get_qos(e, h.q), "dds_get_qos");
  QosProfile p;
  p.name = name;
  dds_reliability_kind_t rk;
  dds_duration_t mbt;
  if (dds_qget_reliability(h.q, &rk, &mbt)) {
    p.reliability = rk == DDS_RELIABILITY_RELIABLE ? Reliability::kReliable : Reliability::kBestEffort;
    p.max_blocking_time = from_cy(mbt);
  }
  dds_durability_kind_t dk;
  if (dds_qget_durability(h.q, &dk)) {
    p.durability = dk == DDS_DURABILITY_TRANSIENT_LOCAL ? Durability::kTransientLocal : Durability::kVolatile;
  }
  dds_history_kind_t hk;
  int32_t depth;
  if (dds_qget_history(h.q, &hk, &depth)) {
    p.history = hk == DDS_HISTORY_KEEP_ALL ? HistoryKind::kKeepAll : HistoryKind::kKeepLast;
    p.depth = depth;
  }
  p.durability_service_depth = p.depth;
  if (writer) {
    dds_duration_t cleanup;
    dds_history_kind_t shk;
    int32_t sdepth, ms, mi, mspi;
    if (dds_qget_durability_service(h.q, &cleanup, &shk, &sdepth, &ms, &mi, &mspi)) {
      p.durability_service_depth = sdepth;
    }
    int32_t strength;
    if (dds_qget_ownership_strength(h.q, &strength)) p.ownership_strength = strength;
  }
  dds_duration_t d;
  if (dds_qget_deadline(h.q, &d)) p.deadline = from_cy(d);
  dds_liveliness_kind_t lk;
  if (dds_qget_liveliness(h.q, &lk, &d)) {
    p.liveliness = lk == DDS_LIVELINESS_AUTOMATIC               ? LivelinessKind::kAutomatic
                   : lk == DDS_LIVELINESS_MANUAL_BY_PARTICIPANT ? LivelinessKind::kManualByParticipant
                                                                : LivelinessKind::kManualByTopic;
    p.liveliness_lease = from_cy(d);
  }
  dds_ownership_kind_t ok;
  if (dds_qget_ownership(h.q, &ok)) {
    p.ownership = ok == DDS_OWNERSHIP_EXCLUSIVE ? Ownership::kExclusive : Ownership::kShared;
  }
  if (dds_qget_latency_budget(h.q, &d)) p.latency_budget = from_cy(d);
  if (dds_qget_lifespan(h.q, &d)) p.lifespan = from_cy(d);
  int32_t ms, mi, mspi;
  if (dds_qget_resource_limits(h.q, &ms, &mi, &mspi)) {
    p.max_samples = ms;
    p.max_instances = mi;
    p.max_samples_per_instance = mspi;
  }
  return p;
}

const CTypeSupport& support_for(std::string_view name) {
  for (const auto& s : type_table()) {
    if (s.name == name) return s;
  }
  throw std::logic_error("Cyclone backend: no type support for " + std::string(name));
}

// Maps Cyclone's local instance handles of remote writers to their GUIDs.
class GuidCache {
 public:
  Guid lookup(dds_entity_t reader, dds_instance_handle_t ih) {
    {
      std::lock_guard<std::mutex> lk(m_);
      auto it = map_.find(ih);
      if (it != map_.end()) return it->second;
    }
    Guid g;
    if (dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader, ih)) {
      g = to_guid(ep->key);
      dds_builtintopic_free_endpoint(ep);
      std::lock_guard<std::mutex> lk(m_);
      map_[ih] = g;
    }
    return g;
  }

  std::optional<Guid> cached(dds_instance_handle_t ih) {
    std::lock_guard<std::mutex> lk(m_);
    auto it = map_.find(ih);
    if (it == map_.end()) return std::nullopt;
    return it->second;
  }

 private:
  std::mutex m_;
  std::map<dds_instance_handle_t, Guid> map_;
};

struct WriterCtx {
  std::string topic;
  EventHandler h;
  void emit(const Event& e) const {
    if (h) h(e);
  }
};

struct ReaderCtx {
  std::string topic;
  ReaderHooks hooks;
  GuidCache guids;
  std::mutex m;  // guards the three below
  std::uint64_t undecodable = 0;
  std::string last_undecodable;
  std::set<Guid> writers;  // matched, as the subscription-matched listener saw them
  void emit(const Event& e) const {
    if (hooks.on_event) hooks.on_event(e);
    if (hooks.waker) hooks.waker->notify();
  }
};

// Parses "... : <4 hex words> #<seq>: deserialization <topic>/<type> failed (<why>)".
struct DroppedSample {
  std::string topic;
  std::string why;
  Guid writer;
};
bool parse_dropped(const char* msg, DroppedSample& out) {
  const std::string m(msg);
  const auto d = m.find("deserialization ");
  const auto f = m.find(" failed", d == std::string::npos ? 0 : d);
  if (d == std::string::npos || f == std::string::npos) return false;
  const std::string what = m.substr(d + 16, f - d - 16);  // "<topic>/<type>"
  const auto slash = what.rfind('/');
  if (slash == std::string::npos) return false;
  out.topic = what.substr(0, slash);
  const auto open = m.find('(', f);
  const auto close = m.rfind(')');
  out.why =
      "Cyclone DDS could not deserialize it (" +
      (open != std::string::npos && close != std::string::npos && close > open ? m.substr(open + 1, close - open - 1)
                                                                               : std::string("no reason given")) +
      ")";
  const auto colon = m.find("): ");
  unsigned w[4];
  if (colon != std::string::npos &&
      std::sscanf(m.c_str() + colon + 3, "%x:%x:%x:%x", &w[0], &w[1], &w[2], &w[3]) == 4) {
    for (int i = 0; i < 4; ++i) {
      for (int b = 0; b < 4; ++b) out.writer.bytes[4 * i + b] = static_cast<std::uint8_t>(w[i] >> (24 - 8 * b));
    }
  }
  return true;
}

// The one log sink of the process (dds_set_log_sink is global).
class LogSink {
 public:
  static LogSink& instance() {
    static LogSink* s = [] {
      auto* sink = new LogSink();  // never destroyed: Cyclone may log until the process ends
      dds_set_log_sink(&LogSink::write, sink);
      return sink;
    }();
    return *s;
  }
  void add(ReaderCtx* c) {
    std::lock_guard<std::mutex> lk(m_);
    readers_.insert(c);
  }
  void remove(ReaderCtx* c) {
    std::lock_guard<std::mutex> lk(m_);
    readers_.erase(c);
  }

  // Lines written to stderr per window; the rest are counted and the count said once after.
  static constexpr int kLinesPerWindow = 20;
  static constexpr std::int64_t kWindowNs = 10'000'000'000;

 private:
  static void write(void* self, const dds_log_data_t* d) { static_cast<LogSink*>(self)->on(d); }

  void on(const dds_log_data_t* d) {
    DroppedSample ds;
    if (d->message && parse_dropped(d->message, ds)) count(ds);
    limited_print(d->message ? d->message : "", d->size);
  }

  // Cyclone's log data carries no usable domain id here (0 for every domain of a process
  // configured with Domain id="any"): a reader of the topic counts the drop; where several
  // readers of it exist (several domains or participants), those matched with the writer do.
  void count(const DroppedSample& ds) {
    std::lock_guard<std::mutex> lk(m_);  // held while reporting: a reader is not deleted meanwhile
    std::vector<ReaderCtx*> of_topic, of_writer;
    for (ReaderCtx* c : readers_) {
      if (c->topic != ds.topic) continue;
      of_topic.push_back(c);
      std::lock_guard<std::mutex> lc(c->m);
      if (c->writers.count(ds.writer)) of_writer.push_back(c);
    }
    for (ReaderCtx* c : of_writer.empty() ? of_topic : of_writer) {
      std::uint64_t n;
      {
        std::lock_guard<std::mutex> lc(c->m);
        n = ++c->undecodable;
        c->last_undecodable = ds.why;
      }
      Event e{EventKind::kInvalidSample, c->topic};
      e.total = static_cast<std::int32_t>(n);
      e.remote = ds.writer;
      e.detail = "undecodable: " + ds.why;
      c->emit(e);
    }
  }

  void limited_print(const char* msg, std::size_t size) {
    std::lock_guard<std::mutex> lk(print_m_);
    const std::int64_t now = now_ns();
    if (now - window_start_ >= kWindowNs) {
      if (suppressed_ > 0) {
        std::fprintf(stderr, "marc: %llu Cyclone DDS log lines suppressed in the last %lld s (at most %d per %lld s)\n",
                     static_cast<unsigned long long>(suppressed_),
                     static_cast<long long>((now - window_start_) / 1'000'000'000), kLinesPerWindow,
                     static_cast<long long>(kWindowNs / 1'000'000'000));
      }
      window_start_ = now;
      printed_ = 0;
      suppressed_ = 0;
    }
    if (printed_ >= kLinesPerWindow) {
      ++suppressed_;
      return;
    }
    ++printed_;
    std::fwrite(msg, 1, size, stderr);
    if (size == 0 || msg[size - 1] != '\n') std::fputc('\n', stderr);
  }

  std::mutex m_;
  std::set<ReaderCtx*> readers_;
  std::mutex print_m_;
  std::int64_t window_start_ = 0;
  int printed_ = 0;
  std::uint64_t suppressed_ = 0;
};

class CyWriter : public RawWriter {
 public:
  CyWriter(dds_entity_t participant, dds_entity_t topic, const CTypeSupport& ts, const QosProfile& p, EventHandler h,
           const std::string& topic_name)
      : ts_(ts), profile_(p.name) {
    ctx_ = std::make_unique<WriterCtx>(WriterCtx{topic_name, std::move(h)});
    QosHandle q;
    apply(p, q.q, true);
    dds_listener_t* l = dds_create_listener(ctx_.get());
    dds_lset_publication_matched(l, [](dds_entity_t, const dds_publication_matched_status_t s, void* a) {
      Event e{EventKind::kPublicationMatched, static_cast<WriterCtx*>(a)->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.current = static_cast<int32_t>(s.current_count);
      e.change = s.current_count_change;
      static_cast<WriterCtx*>(a)->emit(e);
    });
    dds_lset_offered_deadline_missed(l, [](dds_entity_t, const dds_offered_deadline_missed_status_t s, void* a) {
      Event e{EventKind::kOfferedDeadlineMissed, static_cast<WriterCtx*>(a)->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.change = s.total_count_change;
      static_cast<WriterCtx*>(a)->emit(e);
    });
    dds_lset_liveliness_lost(l, [](dds_entity_t, const dds_liveliness_lost_status_t s, void* a) {
      Event e{EventKind::kLivelinessLost, static_cast<WriterCtx*>(a)->topic};
      e.total = static_cast<int32_t>(s.total_count);
      static_cast<WriterCtx*>(a)->emit(e);
    });
    dds_lset_offered_incompatible_qos(l, [](dds_entity_t, const dds_offered_incompatible_qos_status_t s, void* a) {
      Event e{EventKind::kIncompatibleQos, static_cast<WriterCtx*>(a)->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.detail = "policy id " + std::to_string(s.last_policy_id);
      static_cast<WriterCtx*>(a)->emit(e);
    });
    w_ = dds_create_writer(participant, topic, q.q, l);
    dds_delete_listener(l);
    if (w_ < 0) {
      throw ConfigError("Cyclone DDS refused the writer QoS of profile '" + p.name + "' on topic " + topic_name + ": " +
                        dds_strretcode(w_));
    }
    sample_ = dds_alloc(ts_.c_size);
    std::memset(sample_, 0, ts_.c_size);
    ts_.prealloc(sample_);
  }
  ~CyWriter() override {
    dds_set_listener(w_, nullptr);
    dds_delete(w_);
    dds_sample_free(sample_, ts_.desc, DDS_FREE_ALL);
  }
  bool write(const void* s) override {
    std::lock_guard<std::mutex> lk(m_);
    ts_.to_c(s, sample_);
    return dds_write(w_, sample_) >= 0;
  }
  bool dispose(const void* s) override {
    std::lock_guard<std::mutex> lk(m_);
    ts_.to_c(s, sample_);
    return dds_dispose(w_, sample_) >= 0;
  }
  int matched_count() const override {
    dds_publication_matched_status_t st;
    if (dds_get_publication_matched_status(w_, &st) < 0) return 0;
    return static_cast<int>(st.current_count);
  }
  bool wait_for_acks(Duration t) override { return dds_wait_for_acks(w_, to_cy(t)) == DDS_RETCODE_OK; }
  void assert_liveliness() override { dds_assert_liveliness(w_); }
  QosProfile actual_qos() const override { return read_back(w_, profile_, true); }
  Guid guid() const override {
    dds_guid_t g;
    dds_get_guid(w_, &g);
    return to_guid(g);
  }

 private:
  const CTypeSupport& ts_;
  std::string profile_;
  std::unique_ptr<WriterCtx> ctx_;
  dds_entity_t w_ = 0;
  void* sample_ = nullptr;
  std::mutex m_;
};

class CyReader : public RawReader {
 public:
  CyReader(dds_entity_t participant, dds_entity_t topic, const CTypeSupport& ts, const QosProfile& p, ReaderHooks hooks,
           const std::string& topic_name)
      : ts_(ts), profile_(p.name) {
    ctx_ = std::make_unique<ReaderCtx>();
    ctx_->topic = topic_name;
    ctx_->hooks = std::move(hooks);
    QosHandle q;
    apply(p, q.q, false);
    dds_listener_t* l = dds_create_listener(ctx_.get());
    dds_lset_data_available(l, [](dds_entity_t, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      if (c->hooks.on_data) c->hooks.on_data();
      if (c->hooks.waker) c->hooks.waker->notify();
    });
    dds_lset_subscription_matched(l, [](dds_entity_t r, const dds_subscription_matched_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kSubscriptionMatched, c->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.current = static_cast<int32_t>(s.current_count);
      e.change = s.current_count_change;
      if (s.current_count_change > 0) {
        e.remote = c->guids.lookup(r, s.last_publication_handle);
        std::lock_guard<std::mutex> lk(c->m);
        c->writers.insert(e.remote);
      } else if (const auto g = c->guids.cached(s.last_publication_handle)) {
        std::lock_guard<std::mutex> lk(c->m);
        c->writers.erase(*g);
      }
      c->emit(e);
    });
    dds_lset_liveliness_changed(l, [](dds_entity_t r, const dds_liveliness_changed_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kLivelinessChanged, c->topic};
      e.current = static_cast<int32_t>(s.alive_count);
      e.not_alive = static_cast<int32_t>(s.not_alive_count);
      e.change = s.alive_count_change;
      e.remote = c->guids.lookup(r, s.last_publication_handle);
      c->emit(e);
    });
    dds_lset_requested_deadline_missed(l, [](dds_entity_t, const dds_requested_deadline_missed_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kRequestedDeadlineMissed, c->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.change = s.total_count_change;
      c->emit(e);
    });
    dds_lset_sample_lost(l, [](dds_entity_t, const dds_sample_lost_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kSampleLost, c->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.change = s.total_count_change;
      c->emit(e);
    });
    dds_lset_sample_rejected(l, [](dds_entity_t, const dds_sample_rejected_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kSampleRejected, c->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.change = s.total_count_change;
      c->emit(e);
    });
    dds_lset_requested_incompatible_qos(l, [](dds_entity_t, const dds_requested_incompatible_qos_status_t s, void* a) {
      auto* c = static_cast<ReaderCtx*>(a);
      Event e{EventKind::kIncompatibleQos, c->topic};
      e.total = static_cast<int32_t>(s.total_count);
      e.detail = "policy id " + std::to_string(s.last_policy_id);
      c->emit(e);
    });
    r_ = dds_create_reader(participant, topic, q.q, l);
    dds_delete_listener(l);
    if (r_ < 0) {
      throw ConfigError("Cyclone DDS refused the reader QoS of profile '" + p.name + "' on topic " + topic_name + ": " +
                        dds_strretcode(r_));
    }
    LogSink::instance().add(ctx_.get());
  }
  ~CyReader() override {
    LogSink::instance().remove(ctx_.get());
    dds_set_listener(r_, nullptr);
    dds_delete(r_);
  }
  std::uint64_t undecodable(std::string* last) const override {
    std::lock_guard<std::mutex> lk(ctx_->m);
    if (last) *last = ctx_->last_undecodable;
    return ctx_->undecodable;
  }
  bool take(void* out, SampleInfo& info) override {
    void* samples[1] = {nullptr};
    dds_sample_info_t si[1];
    const dds_return_t n = dds_take(r_, samples, si, 1, 1);
    if (n <= 0) return false;
    info.valid_data = si[0].valid_data;
    info.instance_state = si[0].instance_state == DDS_IST_ALIVE                ? InstanceState::kAlive
                          : si[0].instance_state == DDS_IST_NOT_ALIVE_DISPOSED ? InstanceState::kDisposed
                                                                               : InstanceState::kNoWriters;
    info.source_timestamp_ns = si[0].source_timestamp;
    info.reception_timestamp_ns = now_ns();
    info.writer = ctx_->guids.lookup(r_, si[0].publication_handle);
    if (si[0].valid_data) ts_.from_c(samples[0], out);
    dds_return_loan(r_, samples, n);
    return true;
  }
  int matched_count() const override {
    dds_subscription_matched_status_t st;
    if (dds_get_subscription_matched_status(r_, &st) < 0) return 0;
    return static_cast<int>(st.current_count);
  }
  QosProfile actual_qos() const override { return read_back(r_, profile_, false); }
  Guid guid() const override {
    dds_guid_t g;
    dds_get_guid(r_, &g);
    return to_guid(g);
  }

 private:
  const CTypeSupport& ts_;
  std::string profile_;
  std::unique_ptr<ReaderCtx> ctx_;
  dds_entity_t r_ = 0;
};

std::string config_xml(const ParticipantSettings& s) {
  std::string x = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"" + s.interface +
                  "\"/></Interfaces><AllowMulticast>" + (s.multicast ? "spdp" : "false") +
                  "</AllowMulticast></General><Discovery>";
  if (!s.multicast) {
    x += "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>" +
         std::to_string(s.max_participants_per_host) + "</MaxAutoParticipantIndex><Peers>";
    for (const auto& p : s.peers) x += "<Peer address=\"" + p + "\"/>";
    x += "</Peers>";
  }
  x += "<LeaseDuration>" + format_duration(s.lease_duration) + "</LeaseDuration><SPDPInterval>" +
       format_duration(s.announcement_period) + "</SPDPInterval></Discovery><Internal>" + "<HeartbeatInterval>" +
       format_duration(s.heartbeat_period) + "</HeartbeatInterval>" + "<SocketReceiveBufferSize max=\"" +
       std::to_string(s.receive_buffer) + "B\"/>" + "</Internal></Domain></CycloneDDS>";
  return x;
}

// DDS Security's builtin plugins, loaded by library name, and the participant's files.
void set_security(dds_qos_t* q, const SecurityFiles& f) {
  const auto prop = [q](const char* name, const std::string& value) { dds_qset_prop(q, name, value.c_str()); };
  prop("dds.sec.auth.library.path", "dds_security_auth");
  prop("dds.sec.auth.library.init", "init_authentication");
  prop("dds.sec.auth.library.finalize", "finalize_authentication");
  prop("dds.sec.crypto.library.path", "dds_security_crypto");
  prop("dds.sec.crypto.library.init", "init_crypto");
  prop("dds.sec.crypto.library.finalize", "finalize_crypto");
  prop("dds.sec.access.library.path", "dds_security_ac");
  prop("dds.sec.access.library.init", "init_access_control");
  prop("dds.sec.access.library.finalize", "finalize_access_control");
  prop("dds.sec.auth.identity_ca", "file:" + f.identity_ca);
  prop("dds.sec.auth.identity_certificate", "file:" + f.certificate);
  prop("dds.sec.auth.private_key", "file:" + f.private_key);
  prop("dds.sec.access.permissions_ca", "file:" + f.permissions_ca);
  prop("dds.sec.access.governance", "file:" + f.governance);
  prop("dds.sec.access.permissions", "file:" + f.permissions);
}

class CyParticipant : public Participant {
 public:
  CyParticipant(const ParticipantConfig& cfg, const ParticipantSettings& s, std::shared_ptr<const QosFile> qos)
      : Participant(std::move(qos), role_of(cfg)),
        name_(cfg.name),
        domain_(cfg.domain),
        enclave_(cfg.security ? cfg.security->enclave : std::string()) {
    interface_ipv4(s.interface);  // a clear error for a wrong interface name, before Cyclone's
    std::string conf = config_xml(s);
    if (const char* user = std::getenv("CYCLONEDDS_URI"); user && *user) {
      conf += ",";
      conf += user;  // a user's own file refines ours (it comes last)
    }
    // Once per domain and process; a second participant on the domain reuses its config.
    const dds_entity_t dom = dds_create_domain(static_cast<dds_domainid_t>(cfg.domain), conf.c_str());
    if (dom < 0 && dom != DDS_RETCODE_PRECONDITION_NOT_MET) {
      throw ConfigError("Cyclone DDS: cannot create domain " + std::to_string(cfg.domain) + " on interface " +
                        s.interface + ": " + dds_strretcode(dom));
    }
    QosHandle pq;
    const std::string ud = participant_user_data(cfg, Vendor::kCycloneDds);
    dds_qset_userdata(pq.q, ud.data(), ud.size());
    dds_qset_entity_name(pq.q, cfg.name.c_str());
    if (cfg.security) set_security(pq.q, *cfg.security);
    p_ = dds_create_participant(static_cast<dds_domainid_t>(cfg.domain), pq.q, nullptr);
    if (p_ < 0) {
      throw std::runtime_error(
          "Cyclone DDS: create participant on domain " + std::to_string(cfg.domain) + ": " + dds_strretcode(p_) +
          (cfg.security
               ? " (secure, identity '" + cfg.security->enclave + "': check its files with `marc security check`)"
               : std::string()));
    }
    pubs_ = dds_create_reader(p_, DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr);
    subs_ = dds_create_reader(p_, DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr);
    parts_ = dds_create_reader(p_, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr);
  }
  ~CyParticipant() override { dds_delete(p_); }
  std::string not_granted(const std::string& topic, const char* what) const {
    return not_granted_hint(enclave_, topic, what);
  }
  Vendor vendor() const override { return Vendor::kCycloneDds; }
  int domain() const override { return domain_; }
  const std::string& name() const override { return name_; }
  Guid guid() const override {
    dds_guid_t g;
    dds_get_guid(p_, &g);
    return to_guid(g);
  }
  std::unique_ptr<RawWriter> create_writer(const TopicSpec& t, const QosProfile& q, EventHandler h) override {
    const auto& ts = support_for(t.type->name);
    try {
      return std::make_unique<CyWriter>(p_, topic_for(t, ts), ts, q, std::move(h), t.name);
    } catch (const ConfigError& e) {
      throw ConfigError(e.what() + not_granted(t.name, "write"));
    }
  }
  std::unique_ptr<RawReader> create_reader(const TopicSpec& t, const QosProfile& q, ReaderHooks hooks) override {
    const auto& ts = support_for(t.type->name);
    try {
      return std::make_unique<CyReader>(p_, topic_for(t, ts), ts, q, std::move(hooks), t.name);
    } catch (const ConfigError& e) {
      throw ConfigError(e.what() + not_granted(t.name, "read"));
    }
  }
  WriterIdentity writer_identity(const Guid& writer) override {
    const Guid part = writer.participant();
    if (part == guid()) return WriterIdentity{true, true, name_, role()};
    // A matched writer's participant is in Cyclone's discovery data (the builtin topic reads
    // it directly); the retries cover a participant that is not yet, for up to 100 ms.
    for (int attempt = 0; attempt <= 20; ++attempt) {
      if (attempt > 0) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      std::optional<WriterIdentity> id;
      read_all(parts_, [&](void* s) {
        auto* p = static_cast<dds_builtintopic_participant_t*>(s);
        if (!id && to_guid(p->key) == part) id = identity_from_user_data(user_data_of(p));
      });
      if (id) return *id;
    }
    return {};
  }
  std::vector<DiscoveredEndpoint> discovered_endpoints() override {
    std::map<Guid, std::string> part_ud;
    read_all(parts_, [&](void* s) {
      auto* p = static_cast<dds_builtintopic_participant_t*>(s);
      part_ud[to_guid(p->key)] = user_data_of(p);
    });
    std::vector<DiscoveredEndpoint> out;
    for (const bool writer : {true, false}) {
      read_all(writer ? pubs_ : subs_, [&](void* s) {
        auto* e = static_cast<dds_builtintopic_endpoint_t*>(s);
        DiscoveredEndpoint d{writer,
                             e->topic_name ? e->topic_name : "",
                             e->type_name ? e->type_name : "",
                             to_guid(e->key),
                             to_guid(e->participant_key),
                             {},
                             {}};
        auto it = part_ud.find(d.participant);
        if (it != part_ud.end()) {
          d.participant_name = user_data_field(it->second, "name");
          d.vendor = user_data_field(it->second, "vendor");
        }
        dds_reliability_kind_t rk;
        dds_duration_t mbt;
        if (e->qos && dds_qget_reliability(e->qos, &rk, &mbt)) {
          d.reliability = rk == DDS_RELIABILITY_RELIABLE ? Reliability::kReliable : Reliability::kBestEffort;
        }
        dds_durability_kind_t dk;
        if (e->qos && dds_qget_durability(e->qos, &dk)) {
          d.durability = dk == DDS_DURABILITY_VOLATILE ? Durability::kVolatile : Durability::kTransientLocal;
        }
        if (dds_duration_t dl; e->qos && dds_qget_deadline(e->qos, &dl)) d.deadline = from_cy(dl);
        // Not a marc participant: both vendors start their GUID prefix with the RTPS vendor id.
        if (d.vendor.empty()) d.vendor = vendor_name_of(d.guid.bytes[0], d.guid.bytes[1]);
        out.push_back(d);
      });
    }
    return out;
  }

 private:
  static std::string user_data_of(const dds_builtintopic_participant_t* p) {
    void* ud = nullptr;
    size_t sz = 0;
    std::string u;
    if (p->qos && dds_qget_userdata(p->qos, &ud, &sz) && ud) {
      u.assign(static_cast<const char*>(ud), sz);
      dds_free(ud);
    }
    return u;
  }
  template <class F>
  void read_all(dds_entity_t reader, F f) {
    constexpr int kMax = 64;
    void* samples[kMax] = {nullptr};
    dds_sample_info_t si[kMax];
    // read (not take): the builtin readers keep the current picture of the domain.
    const dds_return_t n = dds_read_mask(reader, samples, si, kMax, kMax, DDS_ALIVE_INSTANCE_STATE);
    for (dds_return_t i = 0; i < n; ++i) {
      if (si[i].valid_data) f(samples[i]);
    }
    if (n > 0) dds_return_loan(reader, samples, n);
  }

  dds_entity_t topic_for(const TopicSpec& t, const CTypeSupport& ts) {
    std::lock_guard<std::mutex> lk(m_);
    auto it = topics_.find(t.name);
    if (it != topics_.end()) return it->second;
    const dds_entity_t topic = dds_create_topic(p_, ts.desc, t.name.c_str(), nullptr, nullptr);
    if (topic < 0) {
      throw ConfigError("Cyclone DDS: cannot create topic '" + t.name + "' of type " + ts.name + ": " +
                        dds_strretcode(topic));
    }
    topics_[t.name] = topic;
    return topic;
  }

  std::string name_;
  int domain_;
  std::string enclave_;  // the secure identity's name; empty: plain
  dds_entity_t p_ = 0;
  dds_entity_t pubs_ = 0, subs_ = 0, parts_ = 0;
  std::mutex m_;
  std::map<std::string, dds_entity_t> topics_;
};

}  // namespace

// What Cyclone's receive path does with a payload (serdata_default_from_ser: the encoding
// identifier, then dds_stream_normalize over the type's ops), then what take() does
// (dds_stream_read into idlc's struct, then the converter).
bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why) {
  const auto& ts = support_for(type.name);
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (size < 4) return fail("payload shorter than the encapsulation header");
  if (cdr[0] != 0 || cdr[1] > 1) return fail("encoding identifier not plain CDR (XCDR1)");
  std::vector<char> body(cdr + 4, cdr + size);
  const bool bswap = (cdr[1] == 1) != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  uint32_t off = 0;
  if (body.empty() || dds_stream_normalize_data(body.data(), &off, static_cast<uint32_t>(body.size()), bswap, 1,
                                                ts.desc->m_ops) == nullptr) {
    return fail("Cyclone DDS could not deserialize it (normalize)");
  }
  void* sample = dds_alloc(ts.c_size);
  std::memset(sample, 0, ts.c_size);
  dds_istream_t is;
  dds_istream_init(&is, static_cast<uint32_t>(body.size()), body.data(), 1);
  dds_stream_read(&is, static_cast<char*>(sample), ts.desc->m_ops);
  dds_istream_fini(&is);
  ts.from_c(sample, out);
  dds_sample_free(sample, ts.desc, DDS_FREE_ALL);
  return true;
}

const char* version() { return DDS_VERSION; }

std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, const ParticipantSettings& s,
                                              std::shared_ptr<const QosFile> qos) {
  return std::make_unique<CyParticipant>(cfg, s, std::move(qos));
}

}  // namespace marc::bus::cyclone
