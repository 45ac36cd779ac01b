#include "marc/bus/bus.hpp"
#include "marc/bus/security.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include "backends.hpp"
#include "marc/bus/roles.hpp"

namespace marc::bus {

std::string vendor_versions() {
  return std::string("Fast DDS ") + fastdds::version() + ", Cyclone DDS " + cyclone::version();
}

std::string_view to_string(Vendor v) {
  switch (v) {
    case Vendor::kFastDds:
      return "fastdds";
    case Vendor::kCycloneDds:
      return "cyclonedds";
    case Vendor::kMemory:
      return "memory";
  }
  return "?";
}

Vendor parse_vendor(std::string_view name, std::string_view origin) {
  if (name == "fastdds" || name == "fast" || name == "fastrtps") return Vendor::kFastDds;
  if (name == "cyclonedds" || name == "cyclone") return Vendor::kCycloneDds;
  if (name == "memory") return Vendor::kMemory;
  throw ConfigError(std::string(origin) + ": unknown DDS vendor '" + std::string(name) +
                    "'; use fastdds, cyclonedds or memory (in-process only)");
}

Vendor resolve_vendor(const std::optional<std::string>& cli) {
  if (cli) return parse_vendor(*cli, "--dds");
  if (const char* env = std::getenv("MARC_DDS_VENDOR"); env && *env) {
    return parse_vendor(env, "MARC_DDS_VENDOR");
  }
  return kDefaultVendor;
}

int resolve_domain(const std::optional<int>& cli) {
  int d = 0;
  std::string origin = "--domain";
  if (cli) {
    d = *cli;
  } else if (const char* env = std::getenv("MARC_DOMAIN"); env && *env) {
    origin = "MARC_DOMAIN";
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (*end != '\0') {
      throw ConfigError("MARC_DOMAIN: '" + std::string(env) + "' is not an integer domain id (0..232)");
    }
    d = static_cast<int>(v);
  }
  // RTPS port mapping: 7400 + 250 * domain + offsets must stay below 65536.
  if (d < 0 || d > 232) {
    throw ConfigError(origin + ": domain id " + std::to_string(d) + " is outside 0..232");
  }
  return d;
}

std::string Guid::str() const {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%02x%02x%02x%02x.%02x%02x%02x%02x.%02x%02x%02x%02x.%02x%02x%02x%02x", bytes[0],
                bytes[1], bytes[2], bytes[3], bytes[4], bytes[5], bytes[6], bytes[7], bytes[8], bytes[9], bytes[10],
                bytes[11], bytes[12], bytes[13], bytes[14], bytes[15]);
  return buf;
}

Guid Guid::participant() const {
  Guid g = *this;
  g.bytes[12] = 0x00;
  g.bytes[13] = 0x00;
  g.bytes[14] = 0x01;
  g.bytes[15] = 0xc1;
  return g;
}

std::string_view to_string(EventKind k) {
  switch (k) {
    case EventKind::kPublicationMatched:
      return "publication_matched";
    case EventKind::kSubscriptionMatched:
      return "subscription_matched";
    case EventKind::kLivelinessChanged:
      return "liveliness_changed";
    case EventKind::kLivelinessLost:
      return "liveliness_lost";
    case EventKind::kRequestedDeadlineMissed:
      return "requested_deadline_missed";
    case EventKind::kOfferedDeadlineMissed:
      return "offered_deadline_missed";
    case EventKind::kSampleLost:
      return "sample_lost";
    case EventKind::kSampleRejected:
      return "sample_rejected";
    case EventKind::kIncompatibleQos:
      return "incompatible_qos";
    case EventKind::kInvalidSample:
      return "invalid_sample";
    case EventKind::kRefusedWriter:
      return "refused_writer";
    case EventKind::kSecondWriter:
      return "second_writer";
  }
  return "?";
}

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::unique_ptr<Participant> make_participant(const ParticipantConfig& cfg, std::shared_ptr<const QosFile> qos) {
  if (!qos) throw ConfigError("make_participant: no QoS file given");
  ParticipantSettings settings = cfg.settings ? *cfg.settings : qos->participant();
  // $MARC_IFACE pins the interface when nothing more specific did (a host's processes started
  // by `marc launch --host` inside a network namespace: docs/deployment.md).
  if (!cfg.settings) {
    if (const char* i = std::getenv("MARC_IFACE"); i != nullptr && *i != '\0') settings.interface = i;
  }
  ParticipantConfig secured = cfg;
  if (!secured.security) secured.security = security_from_environment(cfg.name, cfg.vendor);
  if (secured.security) keep_openssl_until_exit();
  switch (cfg.vendor) {
    case Vendor::kFastDds:
      return fastdds::make_participant(secured, settings, std::move(qos));
    case Vendor::kCycloneDds:
      return cyclone::make_participant(secured, settings, std::move(qos));
    case Vendor::kMemory:
      return memory::make_participant(cfg, std::move(qos));
  }
  throw ConfigError("make_participant: unknown vendor");
}

std::unique_ptr<BytesWriter> Participant::create_bytes_writer(const TopicSpec& topic, const QosProfile&) {
  throw ConfigError("raw CDR writes on " + topic.name +
                    " need the Fast DDS backend (--dds fastdds): " + std::string(to_string(vendor())) +
                    " decodes every sample it is given to send and refuses a malformed one");
}

bool decode(Vendor vendor, const types::TypeEntry& type, const std::uint8_t* cdr, std::size_t size, void* out,
            std::string* why) {
  switch (vendor) {
    case Vendor::kFastDds:
      return fastdds::decode_as_reader(type, cdr, size, out, why);
    case Vendor::kCycloneDds:
      return cyclone::decode_as_reader(type, cdr, size, out, why);
    case Vendor::kMemory:
      return memory::decode_as_reader(type, cdr, size, out, why);
  }
  return false;
}

std::string vendor_name_of(std::uint8_t hi, std::uint8_t lo) {
  if (hi == 0x01 && lo == 0x0f) return "fastdds";
  if (hi == 0x01 && lo == 0x10) return "cyclonedds";
  char buf[32];
  std::snprintf(buf, sizeof buf, "vendor 0x%02x%02x", hi, lo);
  return buf;
}

std::string role_of(const ParticipantConfig& cfg) {
  if (!cfg.role.empty()) return cfg.role;
  const std::string head = cfg.name.substr(0, cfg.name.find('.'));
  return is_role(head) ? head : std::string();
}

std::string participant_user_data(const ParticipantConfig& cfg, Vendor v) {
  // "marc;name=<agent>;role=<role>;vendor=<vendor>;pid=<pid>": lets tools map endpoints to
  // agents, and the agents check who gives an order (WriterCheck).
  return "marc;name=" + cfg.name + ";role=" + role_of(cfg) + ";vendor=" + std::string(to_string(v)) +
         ";pid=" + std::to_string(static_cast<long>(::getpid()));
}

WriterIdentity identity_from_user_data(const std::string& ud) {
  WriterIdentity id;
  id.known = true;
  id.marc = ud.rfind("marc;", 0) == 0;
  if (id.marc) {
    id.name = user_data_field(ud, "name");
    id.role = user_data_field(ud, "role");
  }
  return id;
}

std::string user_data_field(const std::string& ud, const std::string& key) {
  if (ud.rfind("marc;", 0) != 0) return {};
  const std::string k = ";" + key + "=";
  const auto p = ud.find(k);
  if (p == std::string::npos) return {};
  const auto e = ud.find(';', p + k.size());
  return ud.substr(p + k.size(), e == std::string::npos ? std::string::npos : e - p - k.size());
}

namespace detail {

std::string refusal_for(const control::WheelCommand& c, const WriterIdentity& id) {
  if (may_command_wheel(id.name, id.role, c.wheel())) return {};
  return "writer '" + id.name + "' (role " + id.role + ") may not command wheel " + std::to_string(c.wheel()) +
         ": a control agent drives its own wheel only";
}

WriterCheck::WriterCheck(Participant& p, std::string topic)
    : p_(&p), topic_(std::move(topic)), single_(single_writer(topic_)) {}

void WriterCheck::judge(Cached& c, std::string* second) {
  c.id = std::make_shared<const WriterIdentity>(p_->writer_identity(c.writer));
  c.at = std::chrono::steady_clock::now();
  const WriterIdentity& id = *c.id;
  if (!id.known) {
    c.refusal = "writer " + c.writer.str() + " of " + topic_ +
                " is not known to discovery (its participant was not seen within 100 ms)";
  } else if (!id.marc) {
    c.refusal = "writer " + c.writer.str() + " of " + topic_ + " is not a marc participant (no marc participant data)";
  } else if (!may_write(id.role, topic_)) {
    c.refusal = "writer '" + id.name + "' (role " + (id.role.empty() ? std::string("none") : id.role) +
                ") may not write " + topic_ + "; see `marc security grants`";
  } else {
    c.refusal.clear();
    if (!single_) return;
    if (first_writer_.empty()) {
      first_writer_ = id.name;
    } else if (id.name != first_writer_ && others_.size() < 64 &&
               std::find(others_.begin(), others_.end(), id.name) == others_.end()) {
      others_.push_back(id.name);
      if (second != nullptr) *second = first_writer_;
    }
  }
}

const std::string& WriterCheck::check(SampleInfo& info, std::string* second) {
  Cached* c = nullptr;
  for (auto& e : cache_) {
    if (e.writer == info.writer) {
      c = &e;
      break;
    }
  }
  if (c == nullptr) {
    if (cache_.size() >= 16) cache_.erase(cache_.begin());
    c = &cache_.emplace_back();
    c->writer = info.writer;
    judge(*c, second);
  } else if (!c->id->known && std::chrono::steady_clock::now() - c->at > std::chrono::seconds(1)) {
    judge(*c, second);  // a writer discovery did not know is looked up again after a second
  }
  info.writer_id = c->id;
  return c->refusal;
}

namespace {

class Asserter {
 public:
  static Asserter& instance() {
    static Asserter a;
    return a;
  }
  void add(RawWriter* w, Duration period) {
    std::lock_guard<std::mutex> lk(m_);
    entries_.push_back({w, period, std::chrono::steady_clock::now()});
    if (!thread_.joinable()) thread_ = std::thread([this] { run(); });
    cv_.notify_all();
  }
  void remove(RawWriter* w) {
    std::lock_guard<std::mutex> lk(m_);  // the thread asserts under m_: none of w in progress
    std::erase_if(entries_, [w](const Entry& e) { return e.w == w; });
  }
  ~Asserter() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  struct Entry {
    RawWriter* w;
    Duration period;
    std::chrono::steady_clock::time_point next;
  };
  void run() {
    std::unique_lock<std::mutex> lk(m_);
    while (!stop_) {
      const auto now = std::chrono::steady_clock::now();
      auto wake = now + std::chrono::seconds(1);
      for (auto& e : entries_) {
        if (e.next <= now) {
          e.w->assert_liveliness();
          e.next = now + e.period;
        }
        wake = std::min(wake, e.next);
      }
      cv_.wait_until(lk, wake, [&] { return stop_; });
    }
  }
  std::mutex m_;
  std::condition_variable cv_;
  std::vector<Entry> entries_;
  std::thread thread_;
  bool stop_ = false;
};

}  // namespace

void assert_every(RawWriter* w, Duration period) { Asserter::instance().add(w, period); }
void unassert(RawWriter* w) { Asserter::instance().remove(w); }

}  // namespace detail

}  // namespace marc::bus
