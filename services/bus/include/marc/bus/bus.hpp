// marc::bus — the one narrow, vendor-neutral interface to DDS. Two backends implement it
// (services/bus/fastdds, services/bus/cyclonedds); no vendor header appears here.
//
//   auto part = bus::make_participant({.vendor = ..., .domain = 42, .name = "planner"}, qos);
//   bus::Writer<marc::mission::Goal> w(*part, "marc/mission/goal");
//   bus::Reader<marc::mission::Goal> r(*part, "marc/mission/goal", &waker);
//   while (waker.wait_for(100ms)) while (r.take(goal, &info)) ...;
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "marc/bus/qos.hpp"
#include "marc/types/types.hpp"

namespace marc::bus {

// kMemory: the in-process backend of marc/bus/memory.hpp (tests, in-process Apps, replay); one
// process only, no network.
enum class Vendor { kFastDds, kCycloneDds, kMemory };
std::string_view to_string(Vendor v);
// "fastdds" | "cyclonedds" | "memory"; throws ConfigError listing the valid names.
Vendor parse_vendor(std::string_view name, std::string_view origin = "--dds");
// --dds value if given, else $MARC_DDS_VENDOR, else the default (Cyclone DDS, see docs/bus.md).
Vendor resolve_vendor(const std::optional<std::string>& cli);
// --domain value if given, else $MARC_DOMAIN, else 0; checked against 0..232.
int resolve_domain(const std::optional<int>& cli);
inline constexpr Vendor kDefaultVendor = Vendor::kCycloneDds;
// "Fast DDS 2.9.1, Cyclone DDS 0.10.2": the versions of the vendors this build is linked with
// (from their headers), for --version.
std::string vendor_versions();

// RTPS GUID (prefix + entity id) of a remote writer/reader/participant.
struct Guid {
  std::array<std::uint8_t, 16> bytes{};
  std::string str() const;  // "010f3b2a.…" hex groups
  bool operator==(const Guid&) const = default;
  bool operator<(const Guid& o) const { return bytes < o.bytes; }
  Guid participant() const;  // same prefix, entity id 000001c1
};

enum class InstanceState { kAlive, kDisposed, kNoWriters };

// Who a remote writer is, from its participant's data in discovery ("marc;name=..;role=..").
// Without DDS Security anyone can claim any name: the check is defence in depth (a peer that is
// not marc's, or a tool's, a sensor's or another wheel's process, cannot give orders); with it,
// the vendor has already refused every writer that the role's permissions do not allow.
struct WriterIdentity {
  bool known = false;  // discovery knows the writer's participant
  bool marc = false;   // and it carries marc's participant data
  std::string name;
  std::string role;
};

struct SampleInfo {
  bool valid_data = true;  // false: an instance-state change, no data
  InstanceState instance_state = InstanceState::kAlive;
  std::int64_t source_timestamp_ns = 0;     // writer's clock (UNIX epoch)
  std::int64_t reception_timestamp_ns = 0;  // our clock, when the backend handed it over
  Guid writer;
  // The writer's participant's name and role (its marc participant data), set only by a reader
  // with ReaderHooks::writers_by_role: shared with the reader's cache (no copy per sample).
  std::shared_ptr<const WriterIdentity> writer_id;
};

enum class EventKind {
  kPublicationMatched,   // writer: a reader matched/unmatched
  kSubscriptionMatched,  // reader: a writer matched/unmatched
  kLivelinessChanged,    // reader: a writer became alive / not alive
  kLivelinessLost,       // writer: we failed to assert liveliness
  kRequestedDeadlineMissed,
  kOfferedDeadlineMissed,
  kSampleLost,
  kSampleRejected,  // by DDS resource limits
  kIncompatibleQos,
  kInvalidSample,  // by our edge: undecodable (cdr_check / the vendor's decoder, detail
                   // starts "undecodable: ") or invalid (marc::types::validate)
  kRefusedWriter,  // by our edge (ReaderHooks::writers_by_role): a writer without the topic's role
  kSecondWriter,   // a second writer identity on a topic one process writes (bus::single_writer)
};
std::string_view to_string(EventKind k);

struct Event {
  EventKind kind;
  std::string topic;
  std::int32_t total = 0;      // cumulative count of this event kind
  std::int32_t current = 0;    // matched count, or alive writers
  std::int32_t change = 0;     // +1 / -1 for matched and alive changes
  std::int32_t not_alive = 0;  // liveliness: writers known but not alive
  Guid remote;                 // the writer/reader concerned, when the vendor says
  std::string detail;          // e.g. the validation problem
};
using EventHandler = std::function<void(const Event&)>;

// Wakes a thread that waits for data or events from several readers: no polling, no sleeps.
class Waker {
 public:
  void notify() {
    {
      std::lock_guard<std::mutex> lk(m_);
      ++generation_;
    }
    cv_.notify_all();
  }
  // Returns true when notified since the last wait (or during this one), false on timeout.
  template <class Rep, class Per>
  bool wait_for(std::chrono::duration<Rep, Per> timeout) {
    std::unique_lock<std::mutex> lk(m_);
    const bool got = cv_.wait_for(lk, timeout, [&] { return generation_ != seen_; });
    seen_ = generation_;
    return got;
  }
  template <class Clock, class Dur>
  bool wait_until(std::chrono::time_point<Clock, Dur> deadline) {
    std::unique_lock<std::mutex> lk(m_);
    const bool got = cv_.wait_until(lk, deadline, [&] { return generation_ != seen_; });
    seen_ = generation_;
    return got;
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
  std::uint64_t seen_ = 0;
};

struct TopicSpec {
  std::string name;
  const types::TypeEntry* type = nullptr;
};

// ---- what a backend implements ----------------------------------------------------------
class RawWriter {
 public:
  virtual ~RawWriter() = default;
  // `sample` points to the C++ type of the topic. false: the vendor refused (logged by caller).
  virtual bool write(const void* sample) = 0;
  virtual bool dispose(const void* sample) = 0;
  virtual int matched_count() const = 0;
  // Blocks until every matched reliable reader acknowledged what was written, or timeout.
  virtual bool wait_for_acks(Duration timeout) = 0;
  virtual void assert_liveliness() = 0;
  virtual QosProfile actual_qos() const = 0;  // read back from the vendor entity
  virtual Guid guid() const = 0;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  // Takes the next sample into `sample` (C++ type of the topic); false when none is left.
  virtual bool take(void* sample, SampleInfo& info) = 0;
  virtual int matched_count() const = 0;
  virtual QosProfile actual_qos() const = 0;
  virtual Guid guid() const = 0;
  // Samples that arrived and could not be decoded (malformed CDR: a bool byte of 7, a
  // sequence past its bound, a truncated payload, ...). They are never handed to take(); each
  // one is also reported as kInvalidSample. `last` gets the latest reason when given.
  virtual std::uint64_t undecodable(std::string* last = nullptr) const = 0;
};

// Writes serialized samples as they are, with no encoding or check: a misbehaving peer for
// the robustness tests, and a faithful replay of recorded bytes. `cdr` starts with the 4-byte
// encapsulation header. Only the Fast DDS backend has one (Cyclone DDS decodes every sample it
// is given to send, and refuses a malformed one before it reaches the wire).
class BytesWriter {
 public:
  virtual ~BytesWriter() = default;
  virtual bool write(const std::uint8_t* cdr, std::size_t size) = 0;
  virtual int matched_count() const = 0;
};

struct ReaderHooks {
  Waker* waker = nullptr;  // notified on data and on every event
  EventHandler on_event;   // called on the vendor's listener thread
  // Called on the vendor's listener thread when samples are available (before the waker).
  // The in-listener delivery path: Reader<T> with a SampleHandler takes and hands over each
  // sample here, with no thread hand-off (see docs/bus.md, "Delivery paths").
  std::function<void()> on_data;
  // Hand over only samples whose writer holds one of the topic's writer roles (bus::may_write;
  // a wheel command only for the writer's own wheel: bus::may_command_wheel); refuse, count and
  // report (kRefusedWriter) the others, and report a second writer identity on a single-writer
  // topic (kSecondWriter). Every reader of an order, a controller, a goal, an injection, the
  // configuration or the fault vector in marc's agents has it (service::command_hooks).
  bool writers_by_role = false;
};

struct DiscoveredEndpoint {
  bool is_writer;
  std::string topic;
  std::string type;
  Guid guid;
  Guid participant;
  std::string participant_name;                        // from participant user data (marc) or empty
  std::string vendor;                                  // "fastdds", "cyclonedds", or "vendor 0x....": RTPS vendor id
  Reliability reliability = Reliability::kBestEffort;  // as the endpoint offers/requests
  Durability durability = Durability::kVolatile;
  Duration deadline = kInfinite;  // offered (writer) / requested (reader) period
};

// A secure participant's files (DDS Security's builtin plugins; marc/bus/security.hpp makes
// them from a keystore). Absolute paths.
struct SecurityFiles {
  std::string enclave;  // the identity's name in its keystore (for messages)
  std::string identity_ca;
  std::string certificate;
  std::string private_key;
  std::string permissions_ca;
  std::string governance;   // signed (S/MIME)
  std::string permissions;  // signed (S/MIME)
};

struct ParticipantConfig {
  Vendor vendor = kDefaultVendor;
  int domain = 0;
  std::string name = "marc";  // agent id; published in participant user data
  // Its role (bus::roles(): what it may write, for the readers that check: ReaderHooks::
  // writers_by_role); published beside the name. Empty: the name up to its first '.' when that is
  // a role ("control.2" -> control), else none (a participant that may write no checked topic).
  std::string role;
  std::optional<ParticipantSettings> settings;  // default: the QoS file's participant section
  // DDS Security; default: from $MARC_SECURITY_KEYSTORE when set (marc/bus/security.hpp), else none.
  std::optional<SecurityFiles> security;
};

class Participant {
 public:
  virtual ~Participant() = default;
  virtual Vendor vendor() const = 0;
  virtual int domain() const = 0;
  virtual const std::string& name() const = 0;
  const std::string& role() const { return role_; }
  virtual Guid guid() const = 0;
  // Who wrote a sample (SampleInfo::writer): its participant's name and role from discovery,
  // this participant's own for its own writers. A participant discovery does not know yet is
  // waited for up to 100 ms (a writer is matched only after its participant was discovered, but
  // the vendors tell their listeners in their own order); after that, known = false.
  virtual WriterIdentity writer_identity(const Guid& writer) = 0;
  virtual std::unique_ptr<RawWriter> create_writer(const TopicSpec& topic, const QosProfile& qos,
                                                   EventHandler on_event) = 0;
  virtual std::unique_ptr<RawReader> create_reader(const TopicSpec& topic, const QosProfile& qos,
                                                   ReaderHooks hooks) = 0;
  // Endpoints of other participants seen by discovery so far (topic list, topic hz, ...).
  virtual std::vector<DiscoveredEndpoint> discovered_endpoints() = 0;
  // See BytesWriter. Throws ConfigError on a backend that has none.
  virtual std::unique_ptr<BytesWriter> create_bytes_writer(const TopicSpec& topic, const QosProfile& qos);
  // The QoS file this participant resolves topic profiles from.
  const QosFile& qos() const { return *qos_; }

 protected:
  Participant(std::shared_ptr<const QosFile> qos, std::string role) : qos_(std::move(qos)), role_(std::move(role)) {}

 private:
  std::shared_ptr<const QosFile> qos_;
  std::string role_;
};

// Creates a participant of the configured vendor. Throws ConfigError / std::runtime_error.
std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, std::shared_ptr<const QosFile> qos);

std::int64_t now_ns();  // UNIX epoch, the clock of SampleInfo timestamps

// ParticipantConfig::role, or the role its name implies (see there); "" for none.
std::string role_of(const ParticipantConfig& cfg);

// Decodes one serialized sample (CDR, 4-byte encapsulation header first) the way a reader of
// that vendor's backend does — the same checks, the same decoder — into `out`, the type's C++
// object: false, with the reason in `why`, where such a reader would drop it as undecodable.
// No participant and no network: the fuzz tests' entry to both backends' decoders.
bool decode(Vendor vendor, const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
            std::string* why = nullptr);

// ---- typed layer ----------------------------------------------------------------------
struct ReaderStats {
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;         // never handed to the caller: undecodable + invalid
  std::uint64_t undecodable = 0;      // of which the backend could not decode (RawReader)
  std::uint64_t refused_writers = 0;  // of which came from a writer without the role
  std::uint64_t second_writers = 0;   // writer identities beside the first on a single-writer topic
  std::string last_rejection;
};

namespace detail {
// One thread per process asserts the liveliness of every registered writer every `period`
// (QosProfile::liveliness_assert). unassert() returns once no assertion of `w` is in progress.
void assert_every(RawWriter* w, Duration period);
void unassert(RawWriter* w);

// Why a sample may not come from `id` beyond its topic's roles ("" when it may): a wheel
// command only from the wheel's own control agent (or fbl).
template <class T>
std::string refusal_for(const T&, const WriterIdentity&) {
  return {};
}
std::string refusal_for(const control::WheelCommand& c, const WriterIdentity& id);

// The reader side of ReaderHooks::writers_by_role: which writers may hand samples over. The
// verdict on a writer is reached once, when it is first seen, and kept with its identity.
class WriterCheck {
 public:
  WriterCheck(Participant& p, std::string topic);
  // "" when the writer may write the topic, else why not; sets info.writer_id. `second` gets
  // the first writer's name when this writer is a new second identity on a single-writer topic.
  const std::string& check(SampleInfo& info, std::string* second);
  template <class T>
  std::string check(const T& sample, SampleInfo& info, std::string* second) {
    const std::string& why = check(info, second);
    return why.empty() ? refusal_for(sample, *info.writer_id) : why;
  }

 private:
  struct Cached {
    Guid writer;
    std::shared_ptr<const WriterIdentity> id;
    std::string refusal;  // "" when it may write the topic
    std::chrono::steady_clock::time_point at;
  };
  void judge(Cached& c, std::string* second);
  Participant* p_;
  std::string topic_;
  bool single_;                // bus::single_writer(topic_)
  std::vector<Cached> cache_;  // the last writers seen (at most 16)
  std::string first_writer_;
  std::vector<std::string> others_;  // second writers reported (at most 64)
};
}  // namespace detail

template <class T>
class Writer {
 public:
  Writer(Participant& p, const std::string& topic, const QosProfile& qos, EventHandler h = {})
      : topic_(topic),
        raw_(p.create_writer(TopicSpec{topic, &types::entry_of<T>()}, qos, std::move(h))),
        asserted_(qos.liveliness_assert > Duration::zero()) {
    if (asserted_) detail::assert_every(raw_.get(), qos.liveliness_assert);
  }
  Writer(Participant& p, const std::string& topic, EventHandler h = {})
      : Writer(p, topic, p.qos().profile_for_topic(topic), std::move(h)) {}
  ~Writer() { unassert(); }
  Writer(Writer&&) noexcept = default;
  Writer& operator=(Writer&& o) noexcept {
    if (this != &o) {
      unassert();
      topic_ = std::move(o.topic_);
      raw_ = std::move(o.raw_);
      refused_ = o.refused_;
      asserted_ = o.asserted_;
    }
    return *this;
  }

  // Validates, then writes. An invalid sample is not sent (returns false, counted); false also
  // when the vendor refused it. [[nodiscard]]: every caller decides what a refusal means.
  [[nodiscard]] bool write(const T& sample) {
    if (!types::validate(sample)) {
      ++refused_;
      return false;
    }
    return raw_->write(&sample);
  }
  [[nodiscard]] bool dispose(const T& key_sample) { return raw_->dispose(&key_sample); }
  int matched_count() const { return raw_->matched_count(); }
  bool wait_for_acks(Duration t) { return raw_->wait_for_acks(t); }
  void assert_liveliness() { raw_->assert_liveliness(); }
  QosProfile actual_qos() const { return raw_->actual_qos(); }
  Guid guid() const { return raw_->guid(); }
  std::uint64_t refused() const { return refused_; }
  const std::string& topic() const { return topic_; }

 private:
  void unassert() {
    if (asserted_ && raw_) detail::unassert(raw_.get());
  }
  std::string topic_;
  std::unique_ptr<RawWriter> raw_;
  std::uint64_t refused_ = 0;
  bool asserted_ = false;
};

template <class T>
using SampleHandler = std::function<void(const T&, const SampleInfo&)>;

// Two delivery paths. Waker path (default): the listener only wakes a thread of yours, which
// calls take(). Listener path (a SampleHandler given): every valid sample is taken and handed to
// the handler on the vendor's listener thread as it arrives — the lowest latency, the handler must
// be short and must not block. take() stays usable from other threads (one mutex per reader).
// Not copyable or movable: the backend's listener holds `this`.
template <class T>
class Reader {
 public:
  Reader(Participant& p, const std::string& topic, const QosProfile& qos, ReaderHooks hooks = {},
         SampleHandler<T> on_sample = {})
      : topic_(topic), on_event_(hooks.on_event), on_sample_(std::move(on_sample)) {
    if (hooks.writers_by_role) check_.emplace(p, topic);
    if (on_sample_) {
      hooks.on_data = [this] { deliver(); };
    }
    raw_ = p.create_reader(TopicSpec{topic, &types::entry_of<T>()}, qos, std::move(hooks));
    {
      std::lock_guard<std::mutex> lk(deliver_mutex_);
      ready_ = true;
    }
    if (on_sample_) deliver();  // what arrived (e.g. TRANSIENT_LOCAL history) before we were ready
  }
  Reader(Participant& p, const std::string& topic, ReaderHooks hooks = {}, SampleHandler<T> on_sample = {})
      : Reader(p, topic, p.qos().reader_profile_for_topic(topic), std::move(hooks), std::move(on_sample)) {}
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;
  // No handler runs once this returns its first statement; then the backend's listener goes.
  ~Reader() {
    {
      std::lock_guard<std::mutex> lk(deliver_mutex_);
      ready_ = false;
    }
    raw_.reset();
  }

  // Next valid sample; invalid ones are dropped, counted and reported as kInvalidSample, and
  // never touch `out`. Instance-state changes (no data) are returned only when `info` is given.
  // With a SampleHandler, a take from another thread waits for a delivery in progress, and
  // hands on a delivery asked for meanwhile (the listener found the mutex taken: deliver()).
  bool take(T& out, SampleInfo* info = nullptr) {
    if (!on_sample_) return take_locked(out, info);
    bool got;
    {
      std::lock_guard<std::mutex> d(deliver_mutex_);
      got = take_locked(out, info);
    }
    if (pending_.load(std::memory_order_acquire)) deliver();
    return got;
  }
  int matched_count() const { return raw_->matched_count(); }
  QosProfile actual_qos() const { return raw_->actual_qos(); }
  // Samples never handed to the caller (undecodable + invalid), without the copies of stats():
  // what an agent's status reports every pass.
  std::uint64_t rejected() const {
    std::uint64_t invalid;
    {
      std::lock_guard<std::mutex> lk(take_mutex_);
      invalid = stats_.rejected;
    }
    return invalid + raw_->undecodable();
  }
  // A copy: the listener thread may be updating the counters.
  ReaderStats stats() const {
    ReaderStats s;
    {
      std::lock_guard<std::mutex> lk(take_mutex_);
      s = stats_;
    }
    std::string last;
    s.undecodable = raw_->undecodable(&last);
    s.rejected += s.undecodable;
    if (s.last_rejection.empty() && !last.empty()) s.last_rejection = "undecodable: " + last;
    return s;
  }
  const std::string& topic() const { return topic_; }
  Guid guid() const { return raw_->guid(); }

 private:
  bool take_locked(T& out, SampleInfo* info) {
    std::lock_guard<std::mutex> lk(take_mutex_);
    SampleInfo si;
    while (raw_->take(&scratch_, si)) {
      if (!si.valid_data) {
        if (info) {
          *info = si;
          return true;
        }
        continue;
      }
      std::string why;
      if (!types::validate(scratch_, &why)) {
        ++stats_.rejected;
        stats_.last_rejection = why;
        report(EventKind::kInvalidSample, stats_.rejected, si.writer, why);
        continue;
      }
      if (check_ && !admit(si)) continue;
      ++stats_.accepted;
      std::swap(out, scratch_);
      if (info) *info = si;
      return true;
    }
    return false;
  }
  bool admit(SampleInfo& si) {
    std::string second;
    const std::string why = check_->check(scratch_, si, &second);
    if (!second.empty()) {
      ++stats_.second_writers;
      report(EventKind::kSecondWriter, stats_.second_writers, si.writer,
             "second writer '" + si.writer_id->name + "' of " + topic_ + " beside '" + second + "'");
    }
    if (why.empty()) return true;
    ++stats_.rejected;
    ++stats_.refused_writers;
    stats_.last_rejection = why;
    report(EventKind::kRefusedWriter, stats_.refused_writers, si.writer, why);
    return false;
  }
  void report(EventKind kind, std::uint64_t total, const Guid& writer, const std::string& detail) {
    if (!on_event_) return;
    Event e{kind, topic_};
    e.total = static_cast<std::int32_t>(total);
    e.remote = writer;
    e.detail = detail;
    on_event_(e);
  }
  // Called on the vendor's listener thread, which holds the vendor reader's lock (Fast DDS
  // 2.9.1: StatefulReader/StatelessReader::change_received), and by the constructor. It must
  // never wait for deliver_mutex_: its holder may be waiting for that vendor lock in take (a
  // CI run's planner deadlocked so, the constructor's delivery against the listener's). A
  // delivery that finds another in progress leaves `pending_` set; the holder drains again.
  void deliver() {
    pending_.store(true, std::memory_order_release);
    while (pending_.load(std::memory_order_acquire)) {
      std::unique_lock<std::mutex> lk(deliver_mutex_, std::try_to_lock);
      if (!lk.owns_lock() || !ready_) return;
      pending_.store(false, std::memory_order_release);
      SampleInfo si;
      while (take_locked(delivered_, &si)) {
        if (si.valid_data) on_sample_(delivered_, si);
      }
    }
  }

  std::string topic_;
  EventHandler on_event_;
  SampleHandler<T> on_sample_;
  std::mutex deliver_mutex_;          // held while handing samples to on_sample_
  bool ready_ = false;                // guarded by deliver_mutex_: constructed and not being destroyed
  std::atomic<bool> pending_{false};  // a delivery was asked for while another ran
  mutable std::mutex take_mutex_;
  T scratch_{};
  T delivered_{};  // guarded by deliver_mutex_
  ReaderStats stats_;
  std::optional<detail::WriterCheck> check_;  // guarded by take_mutex_
  std::unique_ptr<RawReader> raw_;            // last: destroyed first (also reset in ~Reader)
};

}  // namespace marc::bus
