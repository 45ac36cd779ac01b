// The in-memory backend of marc::bus (Vendor::kMemory; marc/bus/memory.hpp says what it is for).
//
// One Domain per domain id holds every endpoint of this process on that id under one mutex.
// A write serializes the sample (the writer's buffer, reused), then under the domain's mutex
// copies the bytes into the queue of each matched reader (slots whose buffers are reused), and
// after releasing it runs the readers' listeners. Listeners run through one per-thread queue of
// notifications so that a write made inside a listener is delivered after it, never inside it
// (the vendors' listener threads give the same guarantee). In steady state a write and a take
// allocate nothing: the buffers, the ring of slots and the notification queue keep capacity.
//
// QoS, as the vendors apply it (docs/bus.md, "The in-memory bus"): matching by topic, type and
// request-offered compatibility (reliability, durability, deadline, liveliness, ownership kind,
// latency budget), kIncompatibleQos on both sides otherwise; reader history KEEP_LAST depth per
// instance or KEEP_ALL up to max_samples (a sample beyond is rejected, kSampleRejected);
// TRANSIENT_LOCAL writers keep durability_service_depth samples per instance and replay them to
// each late-joining TRANSIENT_LOCAL reader; EXCLUSIVE ownership per instance (the strongest alive
// writer that wrote it; ties to the smaller GUID); dispose and NO_WRITERS instance states;
// matched and liveliness events. Not timed: deadlines, lifespans and liveliness leases (a
// test loses liveliness with memory::stall or memory::kill, on demand).
#include <algorithm>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <type_traits>
#include <utility>
#include <vector>

#include "../src/backends.hpp"
#include "marc/bus/memory.hpp"

namespace marc::bus::memory {
namespace {

struct PartCore;
struct WriterCore;
struct ReaderCore;

// ---- listener dispatch -----------------------------------------------------------------
struct Notification {
  std::shared_ptr<ReaderCore> reader;  // data or a reader event
  std::shared_ptr<WriterCore> writer;  // a writer event
  bool has_event = false;
  Event event{EventKind::kPublicationMatched, {}};
};

thread_local int t_depth = 0;
thread_local std::vector<Notification> t_pending;

// The queue, with room reserved at its first use on a thread (an operation that queues nothing,
// e.g. the asserter thread's assertion of a live writer, allocates nothing).
std::vector<Notification>& pending() {
  if (t_pending.capacity() < 64) t_pending.reserve(64);
  return t_pending;
}

void run(Notification& n);

// Scope of one operation that may notify: the outermost one on a thread runs what was queued.
class Dispatch {
 public:
  Dispatch() { ++t_depth; }
  ~Dispatch() {
    if (t_depth > 1) {
      --t_depth;
      return;
    }
    // Still at depth 1 while listeners run: what they write is queued behind, run by this loop.
    for (std::size_t i = 0; i < t_pending.size(); ++i) {
      Notification n = std::move(t_pending[i]);
      run(n);
    }
    t_pending.clear();
    --t_depth;
  }
  Dispatch(const Dispatch&) = delete;
  Dispatch& operator=(const Dispatch&) = delete;
};

// ---- the registry -------------------------------------------------------------------------
struct Slot {
  std::vector<std::uint8_t> cdr;  // empty for an instance-state change
  SampleInfo info;
  std::uint64_t key = 0;
};

// A ring of slots that keeps its buffers: push and pop move no memory once it has grown.
class Ring {
 public:
  std::size_t size() const { return n_; }
  Slot& at(std::size_t i) { return slots_[(head_ + i) % slots_.size()]; }
  Slot& push() {
    if (n_ == slots_.size()) grow();
    Slot& s = slots_[(head_ + n_) % slots_.size()];
    ++n_;
    return s;
  }
  // Swaps the front slot's buffer into `into` (the old buffer of `into` stays for reuse).
  void pop_front_into(Slot& into) {
    Slot& s = slots_[head_];
    std::swap(into.cdr, s.cdr);
    into.info = s.info;
    into.key = s.key;
    head_ = (head_ + 1) % slots_.size();
    --n_;
  }
  void erase(std::size_t i) {
    for (std::size_t j = i; j + 1 < n_; ++j) std::swap(at(j), at(j + 1));
    --n_;
  }
  std::size_t count_key(std::uint64_t key) {
    std::size_t c = 0;
    for (std::size_t i = 0; i < n_; ++i) c += at(i).key == key && !at(i).cdr.empty();
    return c;
  }
  // Index of the oldest data sample of `key`, or size().
  std::size_t oldest_of(std::uint64_t key) {
    for (std::size_t i = 0; i < n_; ++i) {
      if (at(i).key == key && !at(i).cdr.empty()) return i;
    }
    return n_;
  }

 private:
  void grow() {
    std::vector<Slot> bigger(std::max<std::size_t>(8, slots_.size() * 2));
    for (std::size_t i = 0; i < n_; ++i) std::swap(bigger[i], at(i));
    slots_.swap(bigger);
    head_ = 0;
  }
  std::vector<Slot> slots_;
  std::size_t head_ = 0;
  std::size_t n_ = 0;
};

struct Domain;

struct PartCore {
  Domain* domain = nullptr;
  std::string name;
  Guid guid;
  bool dead = false;     // memory::kill: guarded by the domain's mutex
  bool stalled = false;  // memory::stall, until memory::resume: guarded by the domain's mutex
  std::uint32_t next_entity = 1;
};

// What a writer and a reader have alike. Guarded by the domain's mutex unless said otherwise.
struct EndpointCore {
  std::shared_ptr<PartCore> part;
  std::string topic;
  const types::TypeEntry* type = nullptr;
  QosProfile qos;
  Guid guid;
  bool dead = false;
  std::int32_t matched_total = 0;
  std::int32_t incompatible_total = 0;
  bool cb_alive = true;  // guarded by the core's cb_m: its listeners may still run
};

struct WriterCore : EndpointCore, std::enable_shared_from_this<WriterCore> {
  EventHandler on_event;
  bool alive = true;
  std::set<ReaderCore*> matched;
  std::int32_t lost_total = 0;
  Ring history;     // TRANSIENT_LOCAL: what a late joiner gets
  std::mutex cb_m;  // serializes this writer's event listener
};

struct Instance {
  std::set<WriterCore*> writers;  // matched writers that wrote the instance
};

struct ReaderCore : EndpointCore, std::enable_shared_from_this<ReaderCore> {
  ReaderHooks hooks;
  std::set<WriterCore*> matched;
  std::map<std::uint64_t, Instance> instances;
  std::int32_t liveliness_total = 0;
  std::int32_t rejected_total = 0;
  std::mutex q_m;  // guards queue (taken by take() without the domain's mutex)
  Ring queue;
  std::uint64_t undecodable = 0;
  std::string last_undecodable;
  std::recursive_mutex cb_m;  // held while its listeners run and by take; a destructor waits for it

  int alive_writers() const {
    int n = 0;
    for (const WriterCore* w : matched) n += w->alive;
    return n;
  }
};

struct Loss {
  double fraction = 0;
  std::uint64_t state = 0x9E3779B97F4A7C15ULL;
  bool drop() {
    if (fraction <= 0) return false;
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / static_cast<double>(1ULL << 53) < fraction;
  }
};

struct Domain {
  int id = 0;
  std::mutex m;
  std::vector<PartCore*> parts;
  std::vector<std::shared_ptr<WriterCore>> writers;
  std::vector<std::shared_ptr<ReaderCore>> readers;
  std::map<std::string, Loss> loss;
  std::uint32_t next_participant = 1;
  // Every participant that ever joined: a sample outlives its writer's participant in a queue.
  std::map<Guid, WriterIdentity> identities;
};

Domain& domain_of(int id) {
  static std::mutex m;
  static std::map<int, std::unique_ptr<Domain>> domains;  // never freed: cores point into them
  std::lock_guard<std::mutex> lk(m);
  auto& d = domains[id];
  if (!d) {
    d = std::make_unique<Domain>();
    d->id = id;
  }
  return *d;
}

void queue_event(const std::shared_ptr<ReaderCore>& r, Event e) {
  Notification n;
  n.reader = r;
  n.has_event = true;
  n.event = std::move(e);
  pending().push_back(std::move(n));
}
void queue_event(const std::shared_ptr<WriterCore>& w, Event e) {
  Notification n;
  n.writer = w;
  n.has_event = true;
  n.event = std::move(e);
  pending().push_back(std::move(n));
}
void queue_data(const std::shared_ptr<ReaderCore>& r) {
  Notification n;
  n.reader = r;
  pending().push_back(std::move(n));
}

void run(Notification& n) {
  if (n.writer) {
    std::lock_guard<std::mutex> lk(n.writer->cb_m);
    if (n.writer->cb_alive && n.writer->on_event) n.writer->on_event(n.event);
    return;
  }
  ReaderCore& r = *n.reader;
  std::lock_guard<std::recursive_mutex> lk(r.cb_m);
  if (!r.cb_alive) return;
  if (n.has_event) {
    if (r.hooks.on_event) r.hooks.on_event(n.event);
  } else if (r.hooks.on_data) {
    r.hooks.on_data();
  }
  if (r.hooks.waker) r.hooks.waker->notify();
}

Event event(EventKind k, const std::string& topic, std::int32_t total, std::int32_t current, std::int32_t change,
            const Guid& remote) {
  Event e{k, topic};
  e.total = total;
  e.current = current;
  e.change = change;
  e.remote = remote;
  return e;
}

void liveliness_event(const std::shared_ptr<ReaderCore>& r, const WriterCore& w, int change) {
  const int alive = r->alive_writers();
  Event e = event(EventKind::kLivelinessChanged, r->topic, ++r->liveliness_total, alive, change, w.guid);
  e.not_alive = static_cast<std::int32_t>(r->matched.size()) - alive;
  queue_event(r, std::move(e));
}

// Puts one sample (or instance-state change) into r's queue under its history QoS. Caller holds
// the domain's mutex. False when the reader's resource limits refused it.
bool enqueue(ReaderCore& r, const std::uint8_t* cdr, std::size_t size, const SampleInfo& info, std::uint64_t key) {
  std::lock_guard<std::mutex> lk(r.q_m);
  const bool data = size > 0;
  if (data && r.qos.history == HistoryKind::kKeepLast) {
    const auto depth = static_cast<std::size_t>(std::max(1, r.qos.depth));
    while (r.queue.count_key(key) >= depth) r.queue.erase(r.queue.oldest_of(key));
  } else if (data) {
    const bool full = r.qos.max_samples > 0 && r.queue.size() >= static_cast<std::size_t>(r.qos.max_samples);
    const bool inst_full = r.qos.max_samples_per_instance > 0 &&
                           r.queue.count_key(key) >= static_cast<std::size_t>(r.qos.max_samples_per_instance);
    if (full || inst_full) return false;
  }
  Slot& s = r.queue.push();
  s.cdr.assign(cdr, cdr + size);
  s.info = info;
  s.key = key;
  return true;
}

// Exclusive ownership: may `w` deliver instance `key` to `r`? Caller holds the domain's mutex.
bool owns(ReaderCore& r, const WriterCore& w, std::uint64_t key) {
  if (r.qos.ownership != Ownership::kExclusive) return true;
  const auto it = r.instances.find(key);
  if (it == r.instances.end()) return true;  // nobody wrote it yet
  const WriterCore* owner = &w;
  for (WriterCore* o : it->second.writers) {
    if (!o->alive || !r.matched.count(o)) continue;
    if (o->qos.ownership_strength > owner->qos.ownership_strength ||
        (o->qos.ownership_strength == owner->qos.ownership_strength && o->guid < owner->guid)) {
      owner = o;
    }
  }
  return owner == &w;
}

// What a reader of this backend does with a payload: the checked decode (cdr_check inside
// TypeEntry::deserialize), and only when it fails the structural check again for the reason.
bool decode(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out, std::string* why) {
  if (type.deserialize(cdr, size, out)) return true;
  if (why && type.check_cdr(cdr, size, why)) *why = "the decoder refused the payload";
  return false;
}

SampleInfo info_of(const WriterCore& w, bool valid, bus::InstanceState state, std::int64_t src) {
  SampleInfo i;
  i.valid_data = valid;
  i.instance_state = state;
  i.source_timestamp_ns = src;
  i.reception_timestamp_ns = now_ns();
  i.writer = w.guid;
  return i;
}

// One sample of `w` to one matched reader. Caller holds the domain's mutex.
void deliver(ReaderCore& r, WriterCore& w, const std::uint8_t* cdr, std::size_t size, std::uint64_t key,
             std::int64_t source_ns) {
  r.instances[key].writers.insert(&w);  // allocates for a new instance or writer only
  if (!owns(r, w, key)) return;
  if (!enqueue(r, cdr, size, info_of(w, true, bus::InstanceState::kAlive, source_ns), key)) {
    queue_event(r.shared_from_this(), event(EventKind::kSampleRejected, r.topic, ++r.rejected_total, 0, 1, w.guid));
    return;
  }
  queue_data(r.shared_from_this());
}

void state_change(ReaderCore& r, WriterCore& w, std::uint64_t key, bus::InstanceState state) {
  if (enqueue(r, nullptr, 0, info_of(w, false, state, now_ns()), key)) {
    queue_data(r.shared_from_this());
  }
}

// Caller holds the domain's mutex; the events are queued for the Dispatch in scope.
void match(WriterCore& w, ReaderCore& r) {
  if (w.dead || r.dead || w.topic != r.topic || w.type->name != r.type->name) return;
  if (w.matched.count(&r)) return;
  if (const char* policy = unmet_request(w.qos, r.qos)) {
    Event ew = event(EventKind::kIncompatibleQos, w.topic, ++w.incompatible_total, 0, 1, r.guid);
    ew.detail = policy;
    Event er = event(EventKind::kIncompatibleQos, r.topic, ++r.incompatible_total, 0, 1, w.guid);
    er.detail = policy;
    queue_event(w.shared_from_this(), std::move(ew));
    queue_event(r.shared_from_this(), std::move(er));
    return;
  }
  w.matched.insert(&r);
  r.matched.insert(&w);
  queue_event(w.shared_from_this(), event(EventKind::kPublicationMatched, w.topic, ++w.matched_total,
                                          static_cast<std::int32_t>(w.matched.size()), 1, r.guid));
  queue_event(r.shared_from_this(), event(EventKind::kSubscriptionMatched, r.topic, ++r.matched_total,
                                          static_cast<std::int32_t>(r.matched.size()), 1, w.guid));
  if (w.alive) liveliness_event(r.shared_from_this(), w, +1);
  if (w.qos.durability == Durability::kTransientLocal && r.qos.durability == Durability::kTransientLocal) {
    for (std::size_t i = 0; i < w.history.size(); ++i) {
      Slot& s = w.history.at(i);
      deliver(r, w, s.cdr.data(), s.cdr.size(), s.key, s.info.source_timestamp_ns);
    }
  }
}

void unmatch(WriterCore& w, ReaderCore& r) {
  if (!w.matched.count(&r)) return;
  if (w.alive) {  // the writer leaves the alive count; it was never among the not-alive ones
    const int alive = r.alive_writers();
    Event e = event(EventKind::kLivelinessChanged, r.topic, ++r.liveliness_total, alive - 1, -1, w.guid);
    e.not_alive = static_cast<std::int32_t>(r.matched.size()) - alive;
    queue_event(r.shared_from_this(), std::move(e));
  }
  w.matched.erase(&r);
  r.matched.erase(&w);
  for (auto& [key, inst] : r.instances) {
    if (inst.writers.erase(&w) && inst.writers.empty()) {
      state_change(r, w, key, bus::InstanceState::kNoWriters);
    }
  }
  queue_event(w.shared_from_this(), event(EventKind::kPublicationMatched, w.topic, w.matched_total,
                                          static_cast<std::int32_t>(w.matched.size()), -1, r.guid));
  queue_event(r.shared_from_this(), event(EventKind::kSubscriptionMatched, r.topic, r.matched_total,
                                          static_cast<std::int32_t>(r.matched.size()), -1, w.guid));
}

// The writer is alive again (a write or an assertion after memory::stall).
void revive(WriterCore& w) {
  if (w.alive) return;
  w.alive = true;
  for (ReaderCore* r : w.matched) liveliness_event(r->shared_from_this(), w, +1);
}

void lose_liveliness(WriterCore& w) {
  if (!w.alive) return;
  w.alive = false;
  for (ReaderCore* r : w.matched) liveliness_event(r->shared_from_this(), w, -1);
  queue_event(w.shared_from_this(), event(EventKind::kLivelinessLost, w.topic, ++w.lost_total, 0, 1, {}));
}

void remove_writer(Domain& d, WriterCore& w) {
  while (!w.matched.empty()) unmatch(w, **w.matched.begin());
  w.dead = true;
  std::erase_if(d.writers, [&](const auto& p) { return p.get() == &w; });
}

void remove_reader(Domain& d, ReaderCore& r) {
  while (!r.matched.empty()) unmatch(**r.matched.begin(), r);
  {
    std::lock_guard<std::mutex> lk(r.q_m);  // take() reads it under q_m only
    r.dead = true;
  }
  std::erase_if(d.readers, [&](const auto& p) { return p.get() == &r; });
}

Guid make_guid(const PartCore& p, std::uint32_t entity, std::uint8_t kind) {
  Guid g = p.guid;
  g.bytes[12] = static_cast<std::uint8_t>(entity >> 16);
  g.bytes[13] = static_cast<std::uint8_t>(entity >> 8);
  g.bytes[14] = static_cast<std::uint8_t>(entity);
  g.bytes[15] = kind;
  return g;
}

// A new endpoint of `part` on topic `t`: registered in its domain and matched with every endpoint
// of the other kind there (nothing when its participant was killed). Core-specific fields (the
// listeners) are set before: the match events run them once the domain's mutex is released.
template <class Core>
void attach(Core& c, const std::shared_ptr<PartCore>& part, const TopicSpec& t, const QosProfile& q) {
  constexpr bool kWriter = std::is_same_v<Core, WriterCore>;
  c.part = part;
  c.topic = t.name;
  c.type = t.type;
  c.qos = q;
  Dispatch dispatch;
  Domain& d = *part->domain;
  std::lock_guard<std::mutex> lk(d.m);
  const std::uint8_t kind = kWriter ? (t.type->keyed ? 0x02 : 0x03) : (t.type->keyed ? 0x07 : 0x04);
  c.guid = make_guid(*part, part->next_entity++, kind);
  c.dead = part->dead;
  if (c.dead) return;
  if constexpr (kWriter) {
    d.writers.push_back(c.shared_from_this());
    for (auto& r : d.readers) match(c, *r);
  } else {
    d.readers.push_back(c.shared_from_this());
    for (auto& w : d.writers) match(*w, c);
  }
}

// Its own listener goes first (no event of its removal reaches a half-destroyed owner, and one
// running on another thread is waited for), then it leaves the domain.
template <class Core>
void detach(Core& c) {
  {
    std::lock_guard lk(c.cb_m);
    c.cb_alive = false;
  }
  Dispatch dispatch;
  Domain& d = *c.part->domain;
  std::lock_guard<std::mutex> lk(d.m);
  if (c.dead) return;
  if constexpr (std::is_same_v<Core, WriterCore>) {
    remove_writer(d, c);
  } else {
    remove_reader(d, c);
  }
}

template <class Core>
int matched_count_of(const Core& c) {
  std::lock_guard<std::mutex> lk(c.part->domain->m);
  return static_cast<int>(c.matched.size());
}

// ---- the endpoints ------------------------------------------------------------------------
// What a typed writer and a bytes writer share: registration, publishing bytes, removal.
class WriterHandle {
 public:
  WriterHandle(const std::shared_ptr<PartCore>& part, const TopicSpec& t, const QosProfile& q, EventHandler h)
      : core_(std::make_shared<WriterCore>()) {
    core_->on_event = std::move(h);
    attach(*core_, part, t, q);
  }
  ~WriterHandle() { detach(*core_); }
  WriterHandle(const WriterHandle&) = delete;
  WriterHandle& operator=(const WriterHandle&) = delete;

  bool publish(const std::uint8_t* cdr, std::size_t size, std::uint64_t key) {
    Dispatch dispatch;
    Domain& d = *core_->part->domain;
    std::lock_guard<std::mutex> lk(d.m);
    WriterCore& w = *core_;
    if (w.dead || w.part->stalled) return false;
    revive(w);
    const std::int64_t src = now_ns();
    if (w.qos.durability == Durability::kTransientLocal) keep(w, cdr, size, key, src);
    Loss* loss = nullptr;
    if (!d.loss.empty()) {
      auto it = d.loss.find(w.topic);
      if (it != d.loss.end()) loss = &it->second;
    }
    for (ReaderCore* r : w.matched) {
      if (loss && r->qos.reliability == Reliability::kBestEffort && loss->drop()) continue;
      deliver(*r, w, cdr, size, key, src);
    }
    return true;
  }
  bool dispose(std::uint64_t key) {
    Dispatch dispatch;
    Domain& d = *core_->part->domain;
    std::lock_guard<std::mutex> lk(d.m);
    WriterCore& w = *core_;
    if (w.dead || w.part->stalled) return false;
    for (std::size_t i = w.history.oldest_of(key); i < w.history.size(); i = w.history.oldest_of(key)) {
      w.history.erase(i);
    }
    for (ReaderCore* r : w.matched) {
      if (owns(*r, w, key)) state_change(*r, w, key, bus::InstanceState::kDisposed);
    }
    return true;
  }
  void assert_liveliness() {
    Dispatch dispatch;
    std::lock_guard<std::mutex> lk(core_->part->domain->m);
    if (!core_->dead && !core_->part->stalled) revive(*core_);
  }
  int matched_count() const { return matched_count_of(*core_); }
  const WriterCore& core() const { return *core_; }

 private:
  static void keep(WriterCore& w, const std::uint8_t* cdr, std::size_t size, std::uint64_t key, std::int64_t src) {
    if (w.qos.history == HistoryKind::kKeepLast) {
      const auto depth = static_cast<std::size_t>(std::max(1, std::max(w.qos.depth, w.qos.durability_service_depth)));
      while (w.history.count_key(key) >= depth) w.history.erase(w.history.oldest_of(key));
    } else if (w.qos.max_samples > 0 && w.history.size() >= static_cast<std::size_t>(w.qos.max_samples)) {
      w.history.erase(0);
    }
    Slot& s = w.history.push();
    s.cdr.assign(cdr, cdr + size);
    s.info.source_timestamp_ns = src;
    s.key = key;
  }
  std::shared_ptr<WriterCore> core_;
};

class MemWriter : public RawWriter {
 public:
  MemWriter(const std::shared_ptr<PartCore>& part, const TopicSpec& t, const QosProfile& q, EventHandler h)
      : h_(part, t, q, std::move(h)), type_(t.type) {}
  bool write(const void* sample) override {
    if (!type_->serialize(sample, buf_)) return false;
    return h_.publish(buf_.data(), buf_.size(), type_->key_hash(sample));
  }
  bool dispose(const void* sample) override { return h_.dispose(type_->key_hash(sample)); }
  int matched_count() const override { return h_.matched_count(); }
  bool wait_for_acks(Duration) override { return true; }  // delivered when write() returned
  void assert_liveliness() override { h_.assert_liveliness(); }
  QosProfile actual_qos() const override { return h_.core().qos; }
  Guid guid() const override { return h_.core().guid; }

 private:
  WriterHandle h_;
  const types::TypeEntry* type_;
  std::vector<std::uint8_t> buf_;
};

// Bytes as they are, unchecked (a misbehaving peer); the instance is the decoded sample's when
// the bytes decode, else instance 0.
class MemBytesWriter : public BytesWriter {
 public:
  MemBytesWriter(const std::shared_ptr<PartCore>& part, const TopicSpec& t, const QosProfile& q)
      : h_(part, t, q, {}), type_(t.type), scratch_(t.type->create()) {}
  ~MemBytesWriter() override { type_->destroy(scratch_); }
  MemBytesWriter(const MemBytesWriter&) = delete;
  MemBytesWriter& operator=(const MemBytesWriter&) = delete;
  bool write(const std::uint8_t* cdr, std::size_t size) override {
    const std::uint64_t key = type_->keyed && type_->deserialize(cdr, size, scratch_) ? type_->key_hash(scratch_) : 0;
    return h_.publish(cdr, size, key);
  }
  int matched_count() const override { return h_.matched_count(); }

 private:
  WriterHandle h_;
  const types::TypeEntry* type_;
  void* scratch_;
};

class MemReader : public RawReader {
 public:
  MemReader(const std::shared_ptr<PartCore>& part, const TopicSpec& t, const QosProfile& q, ReaderHooks hooks)
      : core_(std::make_shared<ReaderCore>()) {
    core_->hooks = std::move(hooks);
    attach(*core_, part, t, q);
  }
  ~MemReader() override { detach(*core_); }
  MemReader(const MemReader&) = delete;
  MemReader& operator=(const MemReader&) = delete;

  bool take(void* sample, SampleInfo& info) override {
    ReaderCore& r = *core_;
    // The lock its listeners run under, as Fast DDS 2.9.1's take and listener share the
    // reader's mutex: a lock-order inversion against it deadlocks here as it does there.
    std::lock_guard<std::recursive_mutex> listener(r.cb_m);
    for (;;) {
      {
        std::lock_guard<std::mutex> lk(r.q_m);
        if (r.dead || r.queue.size() == 0) return false;
        r.queue.pop_front_into(current_);
      }
      info = current_.info;
      if (!info.valid_data) return true;
      std::string why;
      if (decode(*r.type, current_.cdr.data(), current_.cdr.size(), sample, &why)) return true;
      Event e{EventKind::kInvalidSample, r.topic};
      {
        std::lock_guard<std::mutex> lk(r.q_m);
        e.total = static_cast<std::int32_t>(++r.undecodable);
        r.last_undecodable = why;
      }
      e.remote = info.writer;
      e.detail = "undecodable: " + why;
      Dispatch dispatch;
      queue_event(core_, std::move(e));
    }
  }
  int matched_count() const override { return matched_count_of(*core_); }
  QosProfile actual_qos() const override { return core_->qos; }
  Guid guid() const override { return core_->guid; }
  std::uint64_t undecodable(std::string* last) const override {
    std::lock_guard<std::mutex> lk(core_->q_m);
    if (last) *last = core_->last_undecodable;
    return core_->undecodable;
  }

 private:
  std::shared_ptr<ReaderCore> core_;
  Slot current_;  // take() is serialized by bus::Reader's mutex
};

class MemParticipant : public Participant {
 public:
  MemParticipant(const ParticipantConfig& cfg, std::shared_ptr<const QosFile> qos)
      : Participant(std::move(qos), role_of(cfg)), core_(std::make_shared<PartCore>()) {
    Domain& d = domain_of(cfg.domain);
    core_->domain = &d;
    core_->name = cfg.name;
    std::lock_guard<std::mutex> lk(d.m);
    const auto pid = static_cast<std::uint32_t>(::getpid());
    const std::uint32_t n = d.next_participant++;
    Guid& g = core_->guid;
    g.bytes = {0x4d,
               0x45,  // "ME": not an RTPS vendor id
               static_cast<std::uint8_t>(pid >> 24),
               static_cast<std::uint8_t>(pid >> 16),
               static_cast<std::uint8_t>(pid >> 8),
               static_cast<std::uint8_t>(pid),
               static_cast<std::uint8_t>(n >> 24),
               static_cast<std::uint8_t>(n >> 16),
               static_cast<std::uint8_t>(n >> 8),
               static_cast<std::uint8_t>(n),
               static_cast<std::uint8_t>(cfg.domain >> 8),
               static_cast<std::uint8_t>(cfg.domain),
               0x00,
               0x00,
               0x01,
               0xc1};
    d.parts.push_back(core_.get());
    d.identities[g] = WriterIdentity{true, true, cfg.name, role()};
  }
  ~MemParticipant() override {
    Domain& d = *core_->domain;
    std::lock_guard<std::mutex> lk(d.m);
    std::erase(d.parts, core_.get());
  }
  Vendor vendor() const override { return Vendor::kMemory; }
  int domain() const override { return core_->domain->id; }
  const std::string& name() const override { return core_->name; }
  Guid guid() const override { return core_->guid; }
  WriterIdentity writer_identity(const Guid& writer) override {
    Domain& d = *core_->domain;
    std::lock_guard<std::mutex> lk(d.m);
    auto it = d.identities.find(writer.participant());
    return it == d.identities.end() ? WriterIdentity{} : it->second;
  }
  std::unique_ptr<RawWriter> create_writer(const TopicSpec& t, const QosProfile& q, EventHandler h) override {
    return std::make_unique<MemWriter>(core_, t, q, std::move(h));
  }
  std::unique_ptr<RawReader> create_reader(const TopicSpec& t, const QosProfile& q, ReaderHooks hooks) override {
    return std::make_unique<MemReader>(core_, t, q, std::move(hooks));
  }
  std::unique_ptr<BytesWriter> create_bytes_writer(const TopicSpec& t, const QosProfile& q) override {
    return std::make_unique<MemBytesWriter>(core_, t, q);
  }
  std::vector<DiscoveredEndpoint> discovered_endpoints() override {
    std::vector<DiscoveredEndpoint> out;
    Domain& d = *core_->domain;
    std::lock_guard<std::mutex> lk(d.m);
    auto add = [&](bool is_writer, const auto& e) {
      if (e.part == core_) return;
      DiscoveredEndpoint de{is_writer,    e.topic,  std::string(e.type->name), e.guid,           e.part->guid,
                            e.part->name, "memory", e.qos.reliability,         e.qos.durability, e.qos.deadline};
      out.push_back(std::move(de));
    };
    for (const auto& w : d.writers) add(true, *w);
    for (const auto& r : d.readers) add(false, *r);
    return out;
  }
  PartCore& core() { return *core_; }

 private:
  std::shared_ptr<PartCore> core_;
};

MemParticipant& memory_participant(Participant& p) {
  auto* m = dynamic_cast<MemParticipant*>(&p);
  if (!m) {
    throw ConfigError("bus::memory: participant '" + p.name() + "' is a " + std::string(to_string(p.vendor())) +
                      " participant; only --dds memory participants can be killed or stalled");
  }
  return *m;
}

}  // namespace

std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, std::shared_ptr<const QosFile> qos) {
  return std::make_unique<MemParticipant>(cfg, std::move(qos));
}

bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why) {
  return decode(type, cdr, size, out, why);
}

void kill(Participant& p) {
  PartCore& part = memory_participant(p).core();
  Dispatch dispatch;
  Domain& d = *part.domain;
  std::lock_guard<std::mutex> lk(d.m);
  part.dead = true;
  std::vector<std::shared_ptr<WriterCore>> writers;
  std::vector<std::shared_ptr<ReaderCore>> readers;
  for (auto& w : d.writers) {
    if (w->part.get() == &part) writers.push_back(w);
  }
  for (auto& r : d.readers) {
    if (r->part.get() == &part) readers.push_back(r);
  }
  // First every peer sees the writers lose liveliness (their lease ran out), then the unmatch.
  for (auto& w : writers) {
    if (!w->alive) continue;
    w->alive = false;
    for (ReaderCore* r : w->matched) liveliness_event(r->shared_from_this(), *w, -1);
  }
  for (auto& w : writers) remove_writer(d, *w);
  for (auto& r : readers) remove_reader(d, *r);
}

void stall(Participant& p) {
  PartCore& part = memory_participant(p).core();
  Dispatch dispatch;
  std::lock_guard<std::mutex> lk(part.domain->m);
  part.stalled = true;
  for (auto& w : part.domain->writers) {
    if (w->part.get() == &part) lose_liveliness(*w);
  }
}

void resume(Participant& p) {
  PartCore& part = memory_participant(p).core();
  Dispatch dispatch;
  std::lock_guard<std::mutex> lk(part.domain->m);
  part.stalled = false;
  for (auto& w : part.domain->writers) {
    if (w->part.get() == &part) revive(*w);
  }
}

void set_loss(int domain, const std::string& topic, double fraction) {
  if (!(fraction >= 0.0 && fraction <= 1.0)) {
    throw ConfigError("bus::memory::set_loss: fraction " + std::to_string(fraction) + " on " + topic +
                      " is outside 0..1");
  }
  Domain& d = domain_of(domain);
  std::lock_guard<std::mutex> lk(d.m);
  if (fraction == 0.0) {
    d.loss.erase(topic);
  } else {
    d.loss[topic] = Loss{fraction};
  }
}

std::size_t participant_count(int domain) {
  Domain& d = domain_of(domain);
  std::lock_guard<std::mutex> lk(d.m);
  return d.parts.size();
}

}  // namespace marc::bus::memory
