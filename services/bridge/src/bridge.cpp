#include "marc/bridge/bridge.hpp"

#include <atomic>
#include <string>
#include <vector>

#include "marc/bridge/well_known.hpp"
#include "marc/bus/topics.hpp"
#include "marc/record/recorder.hpp"

namespace marc::bridge {

namespace {

// A typed writer of one operator topic: the client's bytes decoded into T, validated, written.
class Publisher {
 public:
  virtual ~Publisher() = default;
  // "" when written; else why not. undecodable / invalid count the refusals by kind.
  virtual std::string publish(const std::uint8_t* cdr, std::size_t size, std::atomic<std::uint64_t>& undecodable,
                              std::atomic<std::uint64_t>& invalid) = 0;
};

template <class T>
class TypedPublisher final : public Publisher {
 public:
  TypedPublisher(bus::Participant& p, const std::string& topic) : w_(p, topic) {}
  std::string publish(const std::uint8_t* cdr, std::size_t size, std::atomic<std::uint64_t>& undecodable,
                      std::atomic<std::uint64_t>& invalid) override {
    const types::TypeEntry& t = types::entry_of<T>();
    T sample{};
    std::string why;
    if (!t.check_cdr(cdr, size, &why) || !t.deserialize(cdr, size, &sample)) {
      ++undecodable;
      return "not a " + std::string(t.name) + " in XCDR1 with its encapsulation header" +
             (why.empty() ? std::string() : " (" + why + ")");
    }
    if (!t.validate(&sample, &why)) {
      ++invalid;
      return "refused: " + why;
    }
    if (!w_.write(sample)) return "the DDS writer refused it";
    return {};
  }

 private:
  bus::Writer<T> w_;
};

}  // namespace

const std::vector<std::string>& publishable_topics() {
  static const std::vector<std::string> t{std::string(topics::kGoal.name), std::string(topics::kAgentCommand.name)};
  return t;
}

struct Bridge::Impl {
  Impl(bus::Participant& p, BridgeOptions o) : part(p), opt(std::move(o)) {
    if (opt.server.allow_publish) {
      opt.server.publishable = publishable_topics();
      pubs[std::string(topics::kGoal.name)] =
          std::make_unique<TypedPublisher<mission::Goal>>(part, std::string(topics::kGoal.name));
      pubs[std::string(topics::kAgentCommand.name)] =
          std::make_unique<TypedPublisher<agents::AgentCommand>>(part, std::string(topics::kAgentCommand.name));
    }
  }
  bus::Participant& part;
  BridgeOptions opt;
  std::map<std::string, std::unique_ptr<Publisher>> pubs;  // before the server: it calls them
  std::atomic<std::uint64_t> undecodable{0}, invalid{0};
  std::unique_ptr<FoxgloveServer> server;
  std::unique_ptr<record::Recorder> recorder;
  std::uint64_t messages = 0, derived = 0;
  std::size_t channels = 0;
  std::vector<bool> is_derived;  // by channel id: one of --foxglove's (counted apart)
  bool finished = false;
  BridgeSummary summary;
};

Bridge::Bridge(bus::Participant& part, BridgeOptions options, bus::Waker* waker)
    : impl_(std::make_unique<Impl>(part, std::move(options))) {
  Impl& m = *impl_;
  m.server = std::make_unique<FoxgloveServer>(m.opt.server, [&m](const ClientMessage& c) -> std::string {
    if (c.encoding != "cdr") return "encoding '" + c.encoding + "': this bridge takes cdr (XCDR1) only";
    const auto it = m.pubs.find(c.topic);
    if (it == m.pubs.end()) return "not a topic a client may publish on";
    return it->second->publish(c.data, c.size, m.undecodable, m.invalid);
  });
  record::RecorderOptions ro;
  ro.out.clear();  // no file
  ro.include = m.opt.include;
  ro.exclude = m.opt.exclude;
  ro.say = m.opt.say;
  // --foxglove: the recorder derives the well-known channels from the samples it decodes, and
  // hands them on through the tap like the topics (no file: its sink writes nothing).
  if (m.opt.foxglove) ro.derived = recorder_derived(m.opt.origin_lat, m.opt.origin_lon);
  ro.tap.on_channel = [&m](const record::TapChannel& c) {
    m.channels += !c.derived;
    if (m.is_derived.size() <= c.id) m.is_derived.resize(c.id + 1u, false);
    m.is_derived[c.id] = c.derived;
    m.server->advertise(Channel{c.id, c.topic, c.encoding, c.type, c.schema, c.schema_encoding});
  };
  ro.tap.on_message = [&m](std::uint16_t ch, std::uint64_t log_ns, const std::vector<std::uint8_t>& bytes) {
    ++(ch < m.is_derived.size() && m.is_derived[ch] ? m.derived : m.messages);
    m.server->send(ch, log_ns, bytes.data(), bytes.size());
  };
  m.recorder = std::make_unique<record::Recorder>(part, std::move(ro), waker);
}

Bridge::~Bridge() {
  if (impl_ && !impl_->finished) (void)finish();
}

std::uint16_t Bridge::port() const { return impl_->server->port(); }

Bridge::Clock::time_point Bridge::poll() { return impl_->recorder->poll(); }

ServerStats Bridge::stats() const { return impl_->server->stats(); }

BridgeSummary Bridge::finish() {
  Impl& m = *impl_;
  if (m.finished) return m.summary;
  m.finished = true;
  try {
    (void)m.recorder->finish();
  } catch (const std::exception&) {
    // no file: nothing to fail but the last pass; the counts below still hold
  }
  m.server->stop();
  m.summary.server = m.server->stats();
  m.summary.messages = m.messages;
  m.summary.derived = m.derived;
  m.summary.channels = m.channels;
  m.summary.publish_undecodable = m.undecodable.load();
  m.summary.publish_invalid = m.invalid.load();
  return m.summary;
}

}  // namespace marc::bridge
