// marc topic list | echo | hz, marc types: what a user reaches for first when two agents do
// not see each other.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <thread>
#include <tuple>

#include "cli.hpp"
#include "marc/base/cli.hpp"
#include "marc/bus/roles.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"

namespace marc::cli {
namespace {

using namespace std::chrono_literals;

// The type of a topic: the system's table first, then what discovery saw.
const types::TypeEntry& type_of_topic(bus::Participant& p, const std::string& topic, std::chrono::milliseconds wait) {
  if (const auto* t = topics::system_type(topic)) return *t;
  const auto end = std::chrono::steady_clock::now() + wait;
  bus::Waker idle;
  do {
    for (const auto& e : p.discovered_endpoints()) {
      if (e.topic == topic) {
        if (const auto* t = types::find_type(e.type)) return *t;
        throw bus::ConfigError("topic '" + topic + "' has type '" + e.type +
                               "', which is not an IDL type of this build (see `marc types`)");
      }
    }
  } while (!idle.wait_for(100ms) && std::chrono::steady_clock::now() < end);
  throw bus::ConfigError("topic '" + topic + "' is not a system topic and was not discovered in " +
                         std::to_string(wait.count()) + " ms; `marc topic list` shows what exists");
}

// A system topic reads with its plain readers' profile; any other topic with the weakest policies its
// discovered writers all offer (so it matches every one, and gets latched samples if all keep them).
bus::QosProfile reader_qos(bus::Participant& p, const std::string& topic) {
  const bus::Offered offered = bus::weakest_offered(p.discovered_endpoints(), topic);
  if (p.qos().topics().count(topic)) {
    // A tool requests no deadline (a writer offering none, a lockstep stream, is still matched),
    // but on an EXCLUSIVE topic what the writers offer: it passes a dead owner's instance on.
    // Nor liveliness: `marc play` offers AUTOMATIC (bus::tool_qos), and the status topic's
    // MANUAL_BY_TOPIC request made echo match no player (Cyclone: incompatible policy 8).
    auto q = p.qos().reader_profile_for_topic(topic);
    q.deadline = q.ownership == bus::Ownership::kExclusive ? offered.deadline : bus::kInfinite;
    q.liveliness = bus::LivelinessKind::kAutomatic;
    q.liveliness_lease = bus::kInfinite;
    return q;
  }
  bus::QosProfile q;
  q.name = "adapted";
  q.depth = 64;
  q.reliability = offered.reliability;
  q.durability = offered.durability;
  return q;
}

// A writer we cannot match is said, not silently missing (e.g. a deadline it does not offer).
void report_incompatible_qos(const bus::Event& e) {
  if (e.kind == bus::EventKind::kIncompatibleQos) {
    std::fprintf(stderr, "marc: a writer of %s has incompatible QoS (%s)\n", e.topic.c_str(), e.detail.c_str());
  }
}

struct Anything {
  const types::TypeEntry& type;
  void* p;
  explicit Anything(const types::TypeEntry& t) : type(t), p(t.create()) {}
  ~Anything() { type.destroy(p); }
  Anything(const Anything&) = delete;
  Anything& operator=(const Anything&) = delete;
};

void cmd_list(BusOptions& o, double wait_s) {
  auto part = o.connect("marc-topic", std::string(bus::kObserverRole));
  // Discovery has no end: listen for the given window, then print what was seen.
  bus::Waker idle;
  idle.wait_for(std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  struct Row {
    std::string type;
    std::vector<std::string> writers, readers;
  };
  std::map<std::string, Row> rows;
  for (const auto& e : part->discovered_endpoints()) {
    if (e.topic.rfind("DCPS", 0) == 0) continue;
    auto& r = rows[e.topic];
    r.type = e.type;
    const std::string who =
        (e.participant_name.empty() ? e.participant.str().substr(0, 17) : e.participant_name) + "(" + e.vendor + ")";
    (e.is_writer ? r.writers : r.readers).push_back(who);
  }
  std::printf("%-32s %-34s %-7s %s\n", "TOPIC", "TYPE", "W/R", "ENDPOINTS (participant(vendor))");
  for (auto& [topic, r] : rows) {
    std::sort(r.writers.begin(), r.writers.end());
    std::sort(r.readers.begin(), r.readers.end());
    std::string eps;
    for (const auto& w : r.writers) eps += "W:" + w + " ";
    for (const auto& x : r.readers) eps += "R:" + x + " ";
    std::printf("%-32s %-34s %zu/%-5zu %s\n", topic.c_str(), r.type.c_str(), r.writers.size(), r.readers.size(),
                eps.c_str());
  }
  if (rows.empty()) {
    std::printf(
        "(nothing discovered on domain %d with %s in %.1f s: check --domain, --dds is not "
        "needed to see either vendor, and --iface)\n",
        part->domain(), std::string(bus::to_string(part->vendor())).c_str(), wait_s);
  }
}

std::string policies(bus::Reliability r, bus::Durability d, bus::Duration deadline) {
  return std::string(reliability_name(r)) + ", " + std::string(durability_name(d)) + ", deadline " +
         bus::format_duration(deadline);
}

std::string policies(const bus::QosProfile& q) {
  std::string s = q.name + " (" + policies(q.reliability, q.durability, q.deadline) + ", ";
  s += q.history == bus::HistoryKind::kKeepAll ? "keep_all" : "keep_last " + std::to_string(q.depth);
  if (q.durability == bus::Durability::kTransientLocal)
    s += ", service depth " + std::to_string(q.durability_service_depth);
  if (q.ownership == bus::Ownership::kExclusive) s += ", exclusive " + std::to_string(q.ownership_strength);
  return s + ")";
}

// `marc topic info TOPIC`: the topic's profiles in the QoS file and every discovered endpoint with
// what it offers or requests, and for each reader the writers it does not match and why (the
// DDS request-offered rules on reliability, durability and deadline, what discovery carries).
int cmd_info(BusOptions& o, const std::string& topic, double wait_s) {
  auto part = o.connect("marc-topic", std::string(bus::kObserverRole));
  bus::Waker idle;
  idle.wait_for(std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
  std::vector<bus::DiscoveredEndpoint> eps;
  for (const auto& e : part->discovered_endpoints()) {
    if (e.topic == topic) eps.push_back(e);
  }
  std::sort(eps.begin(), eps.end(), [](const auto& a, const auto& b) {
    return std::tie(b.is_writer, a.participant_name, a.guid) < std::tie(a.is_writer, b.participant_name, b.guid);
  });
  const auto* type = topics::system_type(topic);
  std::printf("topic %s, type %s\n", topic.c_str(),
              type ? std::string(type->name).c_str() : (eps.empty() ? "?" : eps.front().type.c_str()));
  const auto& file = part->qos();
  if (file.topics().count(topic)) {
    std::printf("QoS file %s: writers offer %s\n", file.origin().c_str(),
                policies(file.profile_for_topic(topic)).c_str());
    std::printf("  plain readers ask %s\n", policies(file.reader_profile_for_topic(topic)).c_str());
  } else {
    std::printf("QoS file %s: not a system topic (tools read it with what its writers offer)\n", file.origin().c_str());
  }
  if (eps.empty()) {
    std::printf("no endpoint of %s discovered on domain %d in %.1f s\n", topic.c_str(), part->domain(), wait_s);
    return kExitFailed;
  }
  std::printf("%-6s %-18s %-11s %-42s %s\n", "KIND", "PARTICIPANT", "VENDOR", "OFFERS / ASKS", "GUID");
  const auto as_profile = [](const bus::DiscoveredEndpoint& e) {
    bus::QosProfile q;
    q.reliability = e.reliability;
    q.durability = e.durability;
    q.deadline = e.deadline;
    return q;
  };
  for (const auto& e : eps) {
    const std::string who = e.participant_name.empty() ? e.participant.str().substr(0, 17) : e.participant_name;
    std::printf("%-6s %-18s %-11s %-42s %s\n", e.is_writer ? "writer" : "reader", who.c_str(), e.vendor.c_str(),
                policies(e.reliability, e.durability, e.deadline).c_str(), e.guid.str().c_str());
  }
  int unmatched = 0;
  for (const auto& r : eps) {
    if (r.is_writer) continue;
    for (const auto& w : eps) {
      if (!w.is_writer) continue;
      if (const char* policy = bus::unmet_request(as_profile(w), as_profile(r))) {
        ++unmatched;
        std::printf("reader %s does not match writer %s: it asks more %s than offered\n",
                    (r.participant_name.empty() ? r.guid.str() : r.participant_name).c_str(),
                    (w.participant_name.empty() ? w.guid.str() : w.participant_name).c_str(), policy);
      }
    }
  }
  if (unmatched == 0) std::printf("every reader matches every writer (reliability, durability, deadline)\n");
  return kExitOk;
}

void cmd_echo(BusOptions& o, const std::string& topic, int count, bool json, double timeout_s) {
  auto part = o.connect("marc-topic", std::string(bus::kObserverRole));
  const auto& type = type_of_topic(*part, topic, 3000ms);
  bus::Waker waker;
  auto reader = part->create_reader({topic, &type}, reader_qos(*part, topic), {&waker, report_incompatible_qos});
  Anything s(type);
  int shown = 0, rejected = 0;
  const auto end =
      timeout_s > 0 ? std::chrono::steady_clock::now() + std::chrono::milliseconds(static_cast<int>(timeout_s * 1000))
                    : std::chrono::steady_clock::time_point::max();
  while ((count <= 0 || shown < count) && std::chrono::steady_clock::now() < end) {
    waker.wait_for(200ms);
    bus::SampleInfo info;
    while ((count <= 0 || shown < count) && reader->take(s.p, info)) {
      if (!info.valid_data) continue;
      std::string why;
      if (!type.validate(s.p, &why)) {
        ++rejected;
        std::fprintf(stderr, "rejected sample from %s: %s\n", info.writer.str().c_str(), why.c_str());
        continue;
      }
      const auto j = type.to_json(s.p);
      if (json) {
        std::printf("%s\n", j.dump().c_str());
      } else {
        std::printf("--- %s from %s\n%s\n", topic.c_str(), info.writer.str().c_str(), j.dump(2).c_str());
      }
      std::fflush(stdout);
      ++shown;
    }
  }
  if (count > 0 && shown < count) {
    throw std::runtime_error("echo: " + std::to_string(shown) + " of " + std::to_string(count) + " samples of " +
                             topic + " before the timeout (" + std::to_string(rejected) + " rejected)");
  }
}

void cmd_hz(BusOptions& o, const std::string& topic, double duration_s) {
  auto part = o.connect("marc-topic", std::string(bus::kObserverRole));
  const auto& type = type_of_topic(*part, topic, 3000ms);
  bus::Waker waker;
  auto reader = part->create_reader({topic, &type}, reader_qos(*part, topic), {&waker, report_incompatible_qos});
  Anything s(type);
  const auto start = std::chrono::steady_clock::now();
  auto window = start;
  long total = 0, in_window = 0;
  const auto end = start + std::chrono::milliseconds(static_cast<int>(duration_s * 1000));
  while (std::chrono::steady_clock::now() < end) {
    waker.wait_for(100ms);
    bus::SampleInfo info;
    while (reader->take(s.p, info)) {
      if (info.valid_data) ++total, ++in_window;
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - window >= 1s) {
      const double dt = std::chrono::duration<double>(now - window).count();
      std::printf("%s: %.1f Hz (%ld samples in %.2f s)\n", topic.c_str(), in_window / dt, in_window, dt);
      std::fflush(stdout);
      window = now;
      in_window = 0;
    }
  }
  const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s: average %.1f Hz over %.1f s (%ld samples)\n", topic.c_str(), total / dt, dt, total);
}

}  // namespace

void add_topic_commands(CLI::App& app, BusOptions& opts, int& exit_code) {
  // The sub-commands' option values live as long as the callbacks that read them.
  struct Values {
    double list_wait = 2.0;
    std::string info_topic;
    std::string echo_topic;
    int echo_count = 0;
    bool echo_json = false;
    double echo_timeout = 0;
    std::string hz_topic;
    double hz_duration = 5.0;
  };
  auto v = std::make_shared<Values>();
  auto* topic = app.add_subcommand("topic", "inspect topics on the domain: list, info, echo, hz");
  topic->require_subcommand(1);

  auto* list =
      topic->add_subcommand("list", "topics discovered on the domain, with type and the vendor of each endpoint");
  list->add_option("--wait", v->list_wait, "seconds to listen to discovery")->check(CLI::Range(0.1, 60.0));
  opts.add_to(*list);
  list->callback([&opts, v] { cmd_list(opts, v->list_wait); });

  auto* info = topic->add_subcommand("info",
                                     "one topic: its profiles in the QoS file, every endpoint with what it offers "
                                     "or asks, and the readers that do not match a writer (and why)");
  info->add_option("TOPIC", v->info_topic, "topic name, e.g. marc/estimation/state")->required();
  info->add_option("--wait", v->list_wait, "seconds to listen to discovery")->check(CLI::Range(0.1, 60.0));
  opts.add_to(*info);
  info->callback([&opts, v, &exit_code] { exit_code = cmd_info(opts, v->info_topic, v->list_wait); });

  auto* echo = topic->add_subcommand("echo", "print the samples of one topic (validated; rejects reported)");
  echo->add_option("TOPIC", v->echo_topic, "topic name, e.g. marc/agents/status")->required();
  echo->add_option("--count", v->echo_count, "stop after N samples (0: run until stopped)")
      ->check(CLI::NonNegativeNumber);
  echo->add_flag("--json", v->echo_json, "one JSON object per line");
  echo->add_option("--timeout", v->echo_timeout, "give up after S seconds (0: never)")->check(CLI::NonNegativeNumber);
  opts.add_to(*echo);
  echo->callback([&opts, v] { cmd_echo(opts, v->echo_topic, v->echo_count, v->echo_json, v->echo_timeout); });

  auto* hz = topic->add_subcommand("hz", "measure the rate of one topic");
  hz->add_option("TOPIC", v->hz_topic, "topic name")->required();
  hz->add_option("--duration", v->hz_duration, "seconds to measure")->check(CLI::Range(0.5, 3600.0));
  opts.add_to(*hz);
  hz->callback([&opts, v] { cmd_hz(opts, v->hz_topic, v->hz_duration); });

  auto* types_cmd = app.add_subcommand("types", "the system's topics and the IDL type of each");
  types_cmd->callback([] {
    for (const auto& t : topics::all())
      std::printf("%-32s %s\n", std::string(t.name).c_str(), std::string(t.type).c_str());
  });
}

}  // namespace marc::cli
