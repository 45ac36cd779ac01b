// Fast DDS 2.9 backend of marc::bus (C++ API, types from fastddsgen).
//
// Interop and robustness rules applied here (docs/bus.md has the evidence):
//  - only a UDPv4 transport pinned to one interface: no SHM transport and no data sharing, so a
//    SIGKILLed process leaves nothing in /dev/shm;
//  - reliable writers heartbeat every ParticipantSettings::heartbeat_period (100 ms, not 3 s);
//  - unicast discovery through initial peers with a port range wide enough for every agent;
//  - participant lease from the QoS file (default 20 s is far too slow to notice a dead agent);
//  - every fastddsgen type is registered behind GuardedType: fastddsgen's deserialize() catches
//    only NotEnoughMemoryException, so one sample with a bool byte of 7 threw from inside
//    take_next_sample() and ended every Fast DDS reader of the topic (issue 23 item 1). Here a
//    payload is checked (marc::types::cdr_check) before fastcdr sees it, any exception is
//    caught, and the reader drops, counts and reports the sample.
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/config.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>

#include "../src/backends.hpp"
#include "fastdds_types.hpp"

namespace marc::bus::fastdds {
namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::Duration_t;

namespace {

Duration_t to_fast(Duration d) {
  if (d == kInfinite) return eprosima::fastrtps::c_TimeInfinite;
  const auto ns = d.count();
  return Duration_t(static_cast<int32_t>(ns / 1000000000), static_cast<uint32_t>(ns % 1000000000));
}

Duration from_fast(const Duration_t& d) {
  if (d == eprosima::fastrtps::c_TimeInfinite) return kInfinite;
  return Duration(static_cast<std::int64_t>(d.seconds) * 1000000000 + d.nanosec);
}

Guid to_guid(const rtps::GUID_t& g) {
  Guid out;
  std::copy(g.guidPrefix.value, g.guidPrefix.value + 12, out.bytes.begin());
  std::copy(g.entityId.value, g.entityId.value + 4, out.bytes.begin() + 12);
  return out;
}

Guid to_guid(const dds::InstanceHandle_t& h) {
  Guid out;
  for (std::size_t i = 0; i < 16; ++i) out.bytes[i] = h.value[i];
  return out;
}

template <class Q>
void apply_common(const QosProfile& p, Q& q) {
  q.reliability().kind =
      p.reliability == Reliability::kReliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = to_fast(p.max_blocking_time);
  q.durability().kind =
      p.durability == Durability::kTransientLocal ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = p.history == HistoryKind::kKeepAll ? dds::KEEP_ALL_HISTORY_QOS : dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = p.depth;
  q.deadline().period = to_fast(p.deadline);
  q.liveliness().kind = p.liveliness == LivelinessKind::kAutomatic ? dds::AUTOMATIC_LIVELINESS_QOS
                        : p.liveliness == LivelinessKind::kManualByParticipant
                            ? dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS
                            : dds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = to_fast(p.liveliness_lease);
  // Fast DDS needs announcement_period < lease: assert 4 times per lease.
  q.liveliness().announcement_period =
      p.liveliness_lease == kInfinite ? eprosima::fastrtps::c_TimeInfinite : to_fast(p.liveliness_lease / 4);
  q.ownership().kind = p.ownership == Ownership::kExclusive ? dds::EXCLUSIVE_OWNERSHIP_QOS : dds::SHARED_OWNERSHIP_QOS;
  q.latency_budget().duration = to_fast(p.latency_budget);
  q.lifespan().duration = to_fast(p.lifespan);
  // Fast DDS uses 0 for "unlimited" (LENGTH_UNLIMITED = -1 also accepted in 2.9).
  q.resource_limits().max_samples = p.max_samples > 0 ? p.max_samples : 0;
  q.resource_limits().max_instances = p.max_instances > 0 ? p.max_instances : 0;
  q.resource_limits().max_samples_per_instance = p.max_samples_per_instance > 0 ? p.max_samples_per_instance : 0;
  q.data_sharing().off();
}

template <class Q>
QosProfile read_common(const Q& q, const std::string& name) {
  QosProfile p;
  p.name = name;
  p.reliability =
      q.reliability().kind == dds::RELIABLE_RELIABILITY_QOS ? Reliability::kReliable : Reliability::kBestEffort;
  p.max_blocking_time = from_fast(q.reliability().max_blocking_time);
  p.durability =
      q.durability().kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS ? Durability::kTransientLocal : Durability::kVolatile;
  p.history = q.history().kind == dds::KEEP_ALL_HISTORY_QOS ? HistoryKind::kKeepAll : HistoryKind::kKeepLast;
  p.depth = q.history().depth;
  p.deadline = from_fast(q.deadline().period);
  p.liveliness = q.liveliness().kind == dds::AUTOMATIC_LIVELINESS_QOS ? LivelinessKind::kAutomatic
                 : q.liveliness().kind == dds::MANUAL_BY_PARTICIPANT_LIVELINESS_QOS
                     ? LivelinessKind::kManualByParticipant
                     : LivelinessKind::kManualByTopic;
  p.liveliness_lease = from_fast(q.liveliness().lease_duration);
  p.ownership = q.ownership().kind == dds::EXCLUSIVE_OWNERSHIP_QOS ? Ownership::kExclusive : Ownership::kShared;
  p.latency_budget = from_fast(q.latency_budget().duration);
  p.lifespan = from_fast(q.lifespan().duration);
  auto lim = [](int32_t v) { return v > 0 ? v : -1; };
  p.max_samples = lim(q.resource_limits().max_samples);
  p.max_instances = lim(q.resource_limits().max_instances);
  p.max_samples_per_instance = lim(q.resource_limits().max_samples_per_instance);
  return p;
}

// Why the latest deserialize() on this thread failed. Fast DDS 2.9.1 decodes inside
// take_next_sample() on the caller's thread; when deserialize() returns false it removes the
// change and answers NO_DATA, saying nothing of why. FastReader::take() clears this before
// each take and reads it after.
struct DecodeFailure {
  bool failed = false;
  std::string why;
};
thread_local DecodeFailure t_decode;

// A fastddsgen TopicDataType that never throws and never lets a malformed payload reach fastcdr.
class GuardedType : public dds::TopicDataType {
 public:
  GuardedType(dds::TopicDataType* inner, const types::TypeEntry& entry) : inner_(inner), entry_(entry) {
    setName(inner_->getName());
    m_typeSize = inner_->m_typeSize;
    m_isGetKeyDefined = inner_->m_isGetKeyDefined;
    auto_fill_type_object(inner_->auto_fill_type_object());
    auto_fill_type_information(inner_->auto_fill_type_information());
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    try {
      return inner_->serialize(data, payload);
    } catch (...) {
      return false;
    }
  }
  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    std::string why;
    if (!entry_.check_cdr(payload->data, payload->length, &why)) return failed(std::move(why));
    try {
      if (inner_->deserialize(payload, data)) return true;
      why = "fastcdr: payload shorter than the sample";
    } catch (const std::exception& e) {
      why = std::string("fastcdr: ") + e.what();
    } catch (...) {
      why = "fastcdr: unknown exception";
    }
    return failed(std::move(why));
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return inner_->getSerializedSizeProvider(data);
  }
  void* createData() override { return inner_->createData(); }
  void deleteData(void* data) override { inner_->deleteData(data); }
  bool getKey(void* data, rtps::InstanceHandle_t* handle, bool force_md5) override {
    return inner_->getKey(data, handle, force_md5);
  }
  bool is_bounded() const override { return inner_->is_bounded(); }
  bool is_plain() const override { return inner_->is_plain(); }
  bool construct_sample(void* memory) const override { return inner_->construct_sample(memory); }

 private:
  static bool failed(std::string why) {
    t_decode.failed = true;
    t_decode.why = std::move(why);
    return false;
  }
  std::unique_ptr<dds::TopicDataType> inner_;
  const types::TypeEntry& entry_;
};

const types::TypeEntry& entry_named(const std::string& type) {
  const types::TypeEntry* e = types::find_type(type);
  if (!e) throw std::logic_error("Fast DDS backend: no marc type " + type);
  return *e;
}

dds::TopicDataType* guarded(const std::string& type) {
  const FastTypeSupport* sup = find_support(type);
  if (!sup) throw std::logic_error("Fast DDS backend: no type support for " + type);
  return new GuardedType(sup->make(), entry_named(type));
}

// Serialized bytes as the sample: the type of a BytesWriter, registered under the real type's
// name so that the topic matches its readers. The data object is a std::vector<uint8_t>.
class BytesType : public dds::TopicDataType {
 public:
  BytesType(const std::string& name, bool keyed) {
    setName(name.c_str());
    m_typeSize = 1u << 16;
    m_isGetKeyDefined = keyed;
    auto_fill_type_object(false);
    auto_fill_type_information(false);
  }
  bool serialize(void* data, rtps::SerializedPayload_t* payload) override {
    const auto& b = *static_cast<const std::vector<std::uint8_t>*>(data);
    if (b.size() > payload->max_size) return false;
    if (!b.empty()) std::memcpy(payload->data, b.data(), b.size());
    payload->length = static_cast<uint32_t>(b.size());
    payload->encapsulation = b.size() >= 2 && b[1] == 0 ? CDR_BE : CDR_LE;
    return true;
  }
  bool deserialize(rtps::SerializedPayload_t* payload, void* data) override {
    auto& b = *static_cast<std::vector<std::uint8_t>*>(data);
    b.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<uint32_t>(static_cast<std::vector<std::uint8_t>*>(data)->size()); };
  }
  void* createData() override { return new std::vector<std::uint8_t>(); }
  void deleteData(void* data) override { delete static_cast<std::vector<std::uint8_t>*>(data); }
  bool getKey(void*, rtps::InstanceHandle_t* handle, bool) override {
    if (!m_isGetKeyDefined) return false;
    *handle = rtps::InstanceHandle_t();  // one instance: the bytes carry no key we could trust
    return true;
  }
};

class FastParticipant;

class WriterListener : public dds::DataWriterListener {
 public:
  WriterListener(std::string topic, EventHandler h) : topic_(std::move(topic)), h_(std::move(h)) {}
  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
    Event e{EventKind::kPublicationMatched, topic_};
    e.total = s.total_count;
    e.current = s.current_count;
    e.change = s.current_count_change;
    e.remote = to_guid(s.last_subscription_handle);
    emit(e);
  }
  void on_offered_deadline_missed(dds::DataWriter*, const dds::OfferedDeadlineMissedStatus& s) override {
    Event e{EventKind::kOfferedDeadlineMissed, topic_};
    e.total = s.total_count;
    e.change = s.total_count_change;
    emit(e);
  }
  void on_offered_incompatible_qos(dds::DataWriter*, const dds::OfferedIncompatibleQosStatus& s) override {
    Event e{EventKind::kIncompatibleQos, topic_};
    e.total = s.total_count;
    e.detail = "policy id " + std::to_string(s.last_policy_id);
    emit(e);
  }
  void on_liveliness_lost(dds::DataWriter*, const dds::LivelinessLostStatus& s) override {
    Event e{EventKind::kLivelinessLost, topic_};
    e.total = s.total_count;
    emit(e);
  }

 private:
  void emit(const Event& e) {
    if (h_) h_(e);
  }
  std::string topic_;
  EventHandler h_;
};

class ReaderListener : public dds::DataReaderListener {
 public:
  ReaderListener(std::string topic, ReaderHooks hooks) : topic_(std::move(topic)), hooks_(std::move(hooks)) {}
  void on_data_available(dds::DataReader*) override {
    if (hooks_.on_data) hooks_.on_data();
    if (hooks_.waker) hooks_.waker->notify();
  }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    Event e{EventKind::kSubscriptionMatched, topic_};
    e.total = s.total_count;
    e.current = s.current_count;
    e.change = s.current_count_change;
    e.remote = to_guid(s.last_publication_handle);
    emit(e);
  }
  void on_requested_deadline_missed(dds::DataReader*, const dds::RequestedDeadlineMissedStatus& s) override {
    Event e{EventKind::kRequestedDeadlineMissed, topic_};
    e.total = s.total_count;
    e.change = s.total_count_change;
    emit(e);
  }
  void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
    Event e{EventKind::kLivelinessChanged, topic_};
    e.current = s.alive_count;
    e.not_alive = s.not_alive_count;
    e.change = s.alive_count_change;
    e.remote = to_guid(s.last_publication_handle);
    emit(e);
  }
  void on_sample_rejected(dds::DataReader*, const dds::SampleRejectedStatus& s) override {
    Event e{EventKind::kSampleRejected, topic_};
    e.total = s.total_count;
    e.change = s.total_count_change;
    emit(e);
  }
  void on_requested_incompatible_qos(dds::DataReader*, const dds::RequestedIncompatibleQosStatus& s) override {
    Event e{EventKind::kIncompatibleQos, topic_};
    e.total = s.total_count;
    e.detail = "policy id " + std::to_string(s.last_policy_id);
    emit(e);
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& s) override {
    Event e{EventKind::kSampleLost, topic_};
    e.total = s.total_count;
    e.change = s.total_count_change;
    emit(e);
  }
  const std::string& topic() const { return topic_; }
  void report(const Event& e) { emit(e); }

 private:
  void emit(const Event& e) {
    if (hooks_.on_event) hooks_.on_event(e);
    if (hooks_.waker) hooks_.waker->notify();
  }
  std::string topic_;
  ReaderHooks hooks_;
};

class FastWriter : public RawWriter {
 public:
  FastWriter(dds::Publisher* pub, dds::DataWriter* w, std::unique_ptr<WriterListener> l, std::string profile)
      : pub_(pub), w_(w), listener_(std::move(l)), profile_(std::move(profile)) {}
  ~FastWriter() override {
    w_->set_listener(nullptr);
    pub_->delete_datawriter(w_);
  }
  bool write(const void* sample) override { return w_->write(const_cast<void*>(sample)); }
  bool dispose(const void* sample) override {
    return w_->dispose(const_cast<void*>(sample), dds::HANDLE_NIL) == ReturnCode_t::RETCODE_OK;
  }
  int matched_count() const override {
    dds::PublicationMatchedStatus s;
    w_->get_publication_matched_status(s);
    return s.current_count;
  }
  bool wait_for_acks(Duration t) override {
    return w_->wait_for_acknowledgments(to_fast(t)) == ReturnCode_t::RETCODE_OK;
  }
  void assert_liveliness() override { w_->assert_liveliness(); }
  QosProfile actual_qos() const override {
    const auto q = w_->get_qos();
    QosProfile p = read_common(q, profile_);
    p.ownership_strength = static_cast<std::int32_t>(q.ownership_strength().value);
    p.durability_service_depth = q.durability_service().history_depth;
    return p;
  }
  Guid guid() const override { return to_guid(w_->guid()); }

 private:
  dds::Publisher* pub_;
  dds::DataWriter* w_;
  std::unique_ptr<WriterListener> listener_;
  std::string profile_;
};

class FastReader : public RawReader {
 public:
  static constexpr int kMaxUndecodablePerTake = 1024;
  FastReader(dds::Subscriber* sub, dds::DataReader* r, std::unique_ptr<ReaderListener> l, std::string profile)
      : sub_(sub), r_(r), listener_(std::move(l)), profile_(std::move(profile)) {}
  ~FastReader() override {
    r_->set_listener(nullptr);
    sub_->delete_datareader(r_);
  }
  bool take(void* sample, SampleInfo& info) override {
    // Each undecodable sample is removed from the history by the failed take that met it, so
    // the loop ends; the bound only guards against a Fast DDS that would keep it.
    for (int undecodable_in_a_row = 0; undecodable_in_a_row < kMaxUndecodablePerTake;) {
      dds::SampleInfo si;
      t_decode.failed = false;
      ReturnCode_t rc;
      try {
        rc = r_->take_next_sample(sample, &si);
      } catch (const std::exception& e) {  // not from GuardedType: it never throws
        undecodable_seen(Guid{}, std::string("take: ") + e.what());
        return false;
      }
      if (t_decode.failed) {
        // NO_DATA for the undecodable one (Fast DDS 2.9.1), or valid_data on a sample we
        // must not hand over (a Fast DDS that ignores deserialize()'s result).
        const bool named = rc == ReturnCode_t::RETCODE_OK && si.valid_data;
        undecodable_seen(named ? to_guid(si.sample_identity.writer_guid()) : Guid{}, t_decode.why);
        ++undecodable_in_a_row;
        continue;
      }
      if (rc != ReturnCode_t::RETCODE_OK) return false;
      info.valid_data = si.valid_data;
      info.instance_state = si.instance_state == dds::ALIVE_INSTANCE_STATE                ? InstanceState::kAlive
                            : si.instance_state == dds::NOT_ALIVE_DISPOSED_INSTANCE_STATE ? InstanceState::kDisposed
                                                                                          : InstanceState::kNoWriters;
      info.source_timestamp_ns =
          static_cast<std::int64_t>(si.source_timestamp.seconds()) * 1000000000 + si.source_timestamp.nanosec();
      info.reception_timestamp_ns = now_ns();
      // A data sample names its writer; an instance-state change only has the handle.
      info.writer = si.valid_data ? to_guid(si.sample_identity.writer_guid()) : to_guid(si.publication_handle);
      return true;
    }
    return false;
  }
  std::uint64_t undecodable(std::string* last) const override {
    std::lock_guard<std::mutex> lk(undecodable_m_);
    if (last) *last = last_undecodable_;
    return undecodable_;
  }
  int matched_count() const override {
    dds::SubscriptionMatchedStatus s;
    r_->get_subscription_matched_status(s);
    return s.current_count;
  }
  QosProfile actual_qos() const override {
    const auto q = r_->get_qos();
    QosProfile p = read_common(q, profile_);
    p.durability_service_depth = p.depth;  // not a reader policy; reported as the depth
    return p;
  }
  Guid guid() const override { return to_guid(r_->guid()); }

 private:
  void undecodable_seen(const Guid& writer, const std::string& why) {
    std::uint64_t n;
    {
      std::lock_guard<std::mutex> lk(undecodable_m_);
      n = ++undecodable_;
      last_undecodable_ = why;
    }
    Event e{EventKind::kInvalidSample, listener_->topic()};
    e.total = static_cast<std::int32_t>(n);
    e.remote = writer;
    e.detail = "undecodable: " + why;
    listener_->report(e);
  }
  dds::Subscriber* sub_;
  dds::DataReader* r_;
  std::unique_ptr<ReaderListener> listener_;
  std::string profile_;
  mutable std::mutex undecodable_m_;
  std::uint64_t undecodable_ = 0;
  std::string last_undecodable_;
};

class FastBytesWriter : public BytesWriter {
 public:
  FastBytesWriter(dds::Publisher* pub, dds::DataWriter* w) : pub_(pub), w_(w) {}
  ~FastBytesWriter() override { pub_->delete_datawriter(w_); }
  bool write(const std::uint8_t* cdr, std::size_t size) override {
    std::vector<std::uint8_t> b(cdr, cdr + size);
    return w_->write(&b);
  }
  int matched_count() const override {
    dds::PublicationMatchedStatus s;
    w_->get_publication_matched_status(s);
    return s.current_count;
  }

 private:
  dds::Publisher* pub_;
  dds::DataWriter* w_;
};

class DiscoveryListener : public dds::DomainParticipantListener {
 public:
  void on_participant_discovery(dds::DomainParticipant*, rtps::ParticipantDiscoveryInfo&& info) override {
    {
      std::lock_guard<std::mutex> lk(m_);
      const Guid g = to_guid(info.info.m_guid);
      if (info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
          info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT) {
        const auto& ud = info.info.m_userData.data_vec();
        Part p;
        p.user_data.assign(ud.begin(), ud.end());
        p.vendor = vendor_name_of(info.info.m_VendorId[0], info.info.m_VendorId[1]);
        parts_[g] = p;
      } else {
        parts_.erase(g);
      }
    }
    discovered_.notify_all();
  }
  // The identity of a remote participant, waiting up to `wait` for its discovery.
  WriterIdentity identity(const Guid& participant, std::chrono::milliseconds wait) {
    std::unique_lock<std::mutex> lk(m_);
    std::map<Guid, Part>::const_iterator it;
    const bool found = discovered_.wait_for(lk, wait, [&] {
      it = parts_.find(participant);
      return it != parts_.end();
    });
    if (!found) return {};
    return identity_from_user_data(it->second.user_data);
  }
  void on_publisher_discovery(dds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    endpoint(true,
             info.status == rtps::WriterDiscoveryInfo::DISCOVERED_WRITER ||
                 info.status == rtps::WriterDiscoveryInfo::CHANGED_QOS_WRITER,
             to_guid(info.info.guid()), info.info.topicName().to_string(), info.info.typeName().to_string(),
             info.info.m_qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS,
             info.info.m_qos.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS,
             from_fast(info.info.m_qos.m_deadline.period));
  }
  void on_subscriber_discovery(dds::DomainParticipant*, rtps::ReaderDiscoveryInfo&& info) override {
    endpoint(false,
             info.status == rtps::ReaderDiscoveryInfo::DISCOVERED_READER ||
                 info.status == rtps::ReaderDiscoveryInfo::CHANGED_QOS_READER,
             to_guid(info.info.guid()), info.info.topicName().to_string(), info.info.typeName().to_string(),
             info.info.m_qos.m_reliability.kind == dds::RELIABLE_RELIABILITY_QOS,
             info.info.m_qos.m_durability.kind == dds::TRANSIENT_LOCAL_DURABILITY_QOS,
             from_fast(info.info.m_qos.m_deadline.period));
  }
  std::vector<DiscoveredEndpoint> snapshot() {
    std::lock_guard<std::mutex> lk(m_);
    std::vector<DiscoveredEndpoint> out;
    for (const auto& [g, e] : eps_) {
      DiscoveredEndpoint d = e;
      auto it = parts_.find(d.participant);
      if (it != parts_.end()) {
        d.participant_name = user_data_field(it->second.user_data, "name");
        d.vendor = it->second.vendor;
      }
      out.push_back(d);
    }
    return out;
  }

 private:
  struct Part {
    std::string user_data;
    std::string vendor;
  };
  void endpoint(bool writer, bool alive, const Guid& g, std::string topic, std::string type, bool reliable,
                bool durable, Duration deadline) {
    std::lock_guard<std::mutex> lk(m_);
    if (!alive) {
      eps_.erase(g);
      return;
    }
    DiscoveredEndpoint d{writer, std::move(topic), std::move(type), g, g.participant(), {}, {}};
    d.reliability = reliable ? Reliability::kReliable : Reliability::kBestEffort;
    d.durability = durable ? Durability::kTransientLocal : Durability::kVolatile;
    d.deadline = deadline;
    eps_[g] = d;
  }
  std::mutex m_;
  std::condition_variable discovered_;
  std::map<Guid, Part> parts_;
  std::map<Guid, DiscoveredEndpoint> eps_;
};

class FastParticipant : public Participant {
 public:
  FastParticipant(const ParticipantConfig& cfg, const ParticipantSettings& s, std::shared_ptr<const QosFile> qos)
      : Participant(std::move(qos), role_of(cfg)),
        name_(cfg.name),
        domain_(cfg.domain),
        enclave_(cfg.security ? cfg.security->enclave : std::string()) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    dds::DomainParticipantQos pq = dds::PARTICIPANT_QOS_DEFAULT;
    pq.name(cfg.name);
    const std::string ud = participant_user_data(cfg, Vendor::kFastDds);
    pq.user_data().data_vec(std::vector<rtps::octet>(ud.begin(), ud.end()));
    pq.transport().use_builtin_transports = false;
    if (cfg.security) {
      // Fast DDS 2.9 takes only file:// URIs with absolute paths (security_files makes them so).
      auto& props = pq.properties().properties();
      const auto prop = [&props](const std::string& name, const std::string& value) {
        props.emplace_back(name, value);
      };
      const auto& f = *cfg.security;
      prop("dds.sec.auth.plugin", "builtin.PKI-DH");
      prop("dds.sec.auth.builtin.PKI-DH.identity_ca", "file://" + f.identity_ca);
      prop("dds.sec.auth.builtin.PKI-DH.identity_certificate", "file://" + f.certificate);
      prop("dds.sec.auth.builtin.PKI-DH.private_key", "file://" + f.private_key);
      prop("dds.sec.access.plugin", "builtin.Access-Permissions");
      prop("dds.sec.access.builtin.Access-Permissions.permissions_ca", "file://" + f.permissions_ca);
      prop("dds.sec.access.builtin.Access-Permissions.governance", "file://" + f.governance);
      prop("dds.sec.access.builtin.Access-Permissions.permissions", "file://" + f.permissions);
      prop("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    }
    auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
    const std::string ip = interface_ipv4(s.interface);
    udp->interfaceWhiteList.push_back(ip);
    udp->maxInitialPeersRange = static_cast<uint32_t>(s.max_participants_per_host);
    // Asked for, not required: Linux caps it at net.core.rmem_max without an error.
    udp->receiveBufferSize = static_cast<uint32_t>(s.receive_buffer);
    pq.transport().user_transports.push_back(udp);
    auto& disc = pq.wire_protocol().builtin.discovery_config;
    disc.leaseDuration = to_fast(s.lease_duration);
    disc.leaseDuration_announcementperiod = to_fast(s.announcement_period);
    // Announce quickly at start so late joiners meet within a few hundred ms.
    disc.initial_announcements.count = 5;
    disc.initial_announcements.period = Duration_t(0, 100000000);
    if (!s.multicast) {
      for (const auto& peer : s.peers) {
        rtps::Locator_t loc;
        loc.kind = LOCATOR_KIND_UDPv4;
        if (!eprosima::fastrtps::rtps::IPLocator::setIPv4(loc, peer)) {
          throw ConfigError("participant.peers: '" + peer + "' is not an IPv4 address");
        }
        pq.wire_protocol().builtin.initialPeersList.push_back(loc);
      }
    }
    participant_ =
        factory->create_participant(static_cast<dds::DomainId_t>(cfg.domain), pq, &discovery_, dds::StatusMask::none());
    if (!participant_) {
      throw std::runtime_error("Fast DDS: create_participant failed on domain " + std::to_string(cfg.domain) +
                               " (interface " + s.interface + ")" +
                               (cfg.security ? "; secure, identity '" + cfg.security->enclave +
                                                   "': check its files with `marc security check`"
                                             : std::string()));
    }
    heartbeat_ = s.heartbeat_period;
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (!publisher_ || !subscriber_) throw std::runtime_error("Fast DDS: publisher/subscriber");
  }

  ~FastParticipant() override {
    if (!participant_) return;
    participant_->set_listener(nullptr);
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }

  std::string not_granted(const std::string& topic, const char* what) const {
    return not_granted_hint(enclave_, topic, what);
  }
  Vendor vendor() const override { return Vendor::kFastDds; }
  int domain() const override { return domain_; }
  const std::string& name() const override { return name_; }
  Guid guid() const override { return to_guid(participant_->guid()); }
  WriterIdentity writer_identity(const Guid& writer) override {
    if (writer.participant() == guid()) return WriterIdentity{true, true, name_, role()};
    return discovery_.identity(writer.participant(), std::chrono::milliseconds(100));
  }

  std::unique_ptr<RawWriter> create_writer(const TopicSpec& t, const QosProfile& p, EventHandler h) override {
    dds::Topic* topic = topic_for(t);
    dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
    apply_common(p, q);

    q.ownership_strength().value = static_cast<uint32_t>(p.ownership_strength);
    q.durability_service().history_kind = q.history().kind;
    q.durability_service().history_depth = p.durability_service_depth;
    q.reliable_writer_qos().times.heartbeatPeriod = to_fast(heartbeat_);
    q.reliable_writer_qos().times.initialHeartbeatDelay = Duration_t(0, 10000000);
    auto l = std::make_unique<WriterListener>(t.name, std::move(h));
    dds::DataWriter* w = publisher_->create_datawriter(topic, q, l.get(), dds::StatusMask::all());
    if (!w) {
      throw ConfigError("Fast DDS refused the writer QoS of profile '" + p.name + "' on topic " + t.name +
                        " (see its log above)" + not_granted(t.name, "write"));
    }
    return std::make_unique<FastWriter>(publisher_, w, std::move(l), p.name);
  }

  std::unique_ptr<RawReader> create_reader(const TopicSpec& t, const QosProfile& p, ReaderHooks hooks) override {
    dds::Topic* topic = topic_for(t);
    dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
    apply_common(p, q);
    auto l = std::make_unique<ReaderListener>(t.name, std::move(hooks));
    dds::DataReader* r = subscriber_->create_datareader(topic, q, l.get(), dds::StatusMask::all());
    if (!r) {
      throw ConfigError("Fast DDS refused the reader QoS of profile '" + p.name + "' on topic " + t.name +
                        not_granted(t.name, "read"));
    }
    return std::make_unique<FastReader>(subscriber_, r, std::move(l), p.name);
  }

  std::vector<DiscoveredEndpoint> discovered_endpoints() override { return discovery_.snapshot(); }

  std::unique_ptr<BytesWriter> create_bytes_writer(const TopicSpec& t, const QosProfile& p) override {
    const std::string type(t.type->name);
    dds::Topic* topic = nullptr;
    {
      std::lock_guard<std::mutex> lk(m_);
      if (types_.count(type)) {
        throw ConfigError("a BytesWriter of " + type + " needs a participant without typed " +
                          "endpoints of that type (create one for it)");
      }
      if (!bytes_types_.count(type)) {
        dds::TypeSupport ts(new BytesType(type, t.type->keyed));
        if (ts.register_type(participant_, type) != ReturnCode_t::RETCODE_OK) {
          throw std::runtime_error("Fast DDS: register_type (bytes) " + type);
        }
        bytes_types_[type] = ts;
      }
      auto it = topics_.find(t.name);
      topic = it != topics_.end() ? it->second : participant_->create_topic(t.name, type, dds::TOPIC_QOS_DEFAULT);
      if (!topic) throw ConfigError("Fast DDS: cannot create topic '" + t.name + "'");
      topics_[t.name] = topic;
    }
    dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
    apply_common(p, q);
    q.reliable_writer_qos().times.heartbeatPeriod = to_fast(heartbeat_);
    dds::DataWriter* w = publisher_->create_datawriter(topic, q, nullptr, dds::StatusMask::none());
    if (!w) throw ConfigError("Fast DDS refused the bytes writer QoS on topic " + t.name);
    return std::make_unique<FastBytesWriter>(publisher_, w);
  }

 private:
  dds::Topic* topic_for(const TopicSpec& t) {
    std::lock_guard<std::mutex> lk(m_);
    auto it = topics_.find(t.name);
    if (it != topics_.end()) {
      if (it->second->get_type_name() != std::string(t.type->name)) {
        throw ConfigError("topic " + t.name + " already has type " + it->second->get_type_name());
      }
      return it->second;
    }
    const std::string type(t.type->name);
    if (bytes_types_.count(type)) {
      throw ConfigError("topic " + t.name + ": type " + type +
                        " is registered for raw bytes in this participant (a BytesWriter)");
    }
    if (!types_.count(type)) {
      dds::TypeSupport ts(guarded(type));
      if (ts.register_type(participant_, type) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error("Fast DDS: register_type " + type);
      }
      types_[type] = ts;
    }
    dds::Topic* topic = participant_->create_topic(t.name, type, dds::TOPIC_QOS_DEFAULT);
    if (!topic) throw ConfigError("Fast DDS: cannot create topic '" + t.name + "'");
    topics_[t.name] = topic;
    return topic;
  }

  std::string name_;
  int domain_;
  std::string enclave_;  // the secure identity's name; empty: plain
  Duration heartbeat_{};
  DiscoveryListener discovery_;
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::mutex m_;
  std::map<std::string, dds::Topic*> topics_;
  std::map<std::string, dds::TypeSupport> types_;
  std::map<std::string, dds::TypeSupport> bytes_types_;
};

}  // namespace

const FastTypeSupport* find_support(const std::string& type_name) {
  for (const auto& s : type_table()) {
    if (s.name == type_name) return &s;
  }
  return nullptr;
}

bool decode_as_reader(const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
                      std::string* why) {
  static std::mutex m;
  static std::map<std::string, std::unique_ptr<dds::TopicDataType>> cache;
  dds::TopicDataType* t;
  {
    std::lock_guard<std::mutex> lk(m);
    auto& slot = cache[std::string(type.name)];
    if (!slot) slot.reset(guarded(std::string(type.name)));
    t = slot.get();
  }
  rtps::SerializedPayload_t payload(static_cast<uint32_t>(size));
  if (size) std::memcpy(payload.data, cdr, size);
  payload.length = static_cast<uint32_t>(size);
  t_decode.failed = false;
  const bool ok = t->deserialize(&payload, out);
  if (!ok && why) *why = t_decode.why;
  return ok;
}

const char* version() { return FASTRTPS_VERSION_STR; }

std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, const ParticipantSettings& s,
                                              std::shared_ptr<const QosFile> qos) {
  return std::make_unique<FastParticipant>(cfg, s, std::move(qos));
}

}  // namespace marc::bus::fastdds
