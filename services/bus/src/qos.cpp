#include "marc/bus/qos.hpp"
#include "marc/base/paths.hpp"
#include "marc/bus/yaml_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace marc::bus {
namespace {

std::string where(const std::string& origin, const YAML::Node& n) {
  const auto m = n.Mark();
  return origin + ":" + std::to_string(m.line + 1);
}

[[noreturn]] void fail(const std::string& origin, const YAML::Node& n, const std::string& msg) {
  throw ConfigError(where(origin, n) + ": " + msg);
}

template <class E>
E pick(const std::string& origin, const YAML::Node& n, const std::string& key,
       const std::vector<std::pair<std::string, E>>& choices) {
  const auto v = n.as<std::string>();
  for (const auto& [name, e] : choices) {
    if (v == name) return e;
  }
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : " | ") + c.first;
  fail(origin, n, "key '" + key + "': '" + v + "' is not one of " + list);
}

Duration duration_of(const std::string& origin, const YAML::Node& n, const std::string& key) {
  const auto d = n.IsScalar() ? parse_duration(n.as<std::string>()) : std::nullopt;
  if (!d) {
    fail(origin, n,
         "key '" + key + "': '" + (n.IsScalar() ? n.as<std::string>() : std::string("?")) +
             "' is not a duration; write e.g. 250ms, 2s, 100us or infinite");
  }
  return *d;
}

std::int32_t int_of(const std::string& origin, const YAML::Node& n, const std::string& key, std::int64_t lo,
                    std::int64_t hi) {
  std::int64_t v = 0;
  if (!n.IsScalar() || !YAML::convert<std::int64_t>::decode(n, v) || v < lo || v > hi) {
    fail(origin, n,
         "key '" + key + "': '" + (n.IsScalar() ? n.as<std::string>() : std::string("?")) +
             "' must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<std::int32_t>(v);
}

// A size: bytes, or with a unit (KiB, MiB), in [64 KiB, 256 MiB].
std::int64_t bytes_of(const std::string& origin, const YAML::Node& n, const std::string& key) {
  const std::string text = n.IsScalar() ? n.as<std::string>() : std::string("?");
  std::int64_t v = -1;
  std::size_t used = 0;
  try {
    v = std::stoll(text, &used);
  } catch (const std::exception&) {
    v = -1;
  }
  const std::string unit = v >= 0 ? text.substr(used) : "";
  if (unit == "KiB")
    v <<= 10;
  else if (unit == "MiB")
    v <<= 20;
  else if (!unit.empty() && unit != "B")
    v = -1;
  if (v < (64 << 10) || v > (256ll << 20)) {
    fail(origin, n,
         "key '" + key + "': '" + text + "' must be a size in [64KiB, 256MiB]; write e.g. 1MiB, 512KiB or 1048576");
  }
  return v;
}

bool bool_of(const std::string& origin, const YAML::Node& n, const std::string& key) {
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    fail(origin, n, "key '" + key + "' must be true or false");
  }
  return v;
}

void check_keys(const std::string& origin, const YAML::Node& map, const std::string& what,
                const std::set<std::string>& allowed) {
  if (!map.IsMap()) fail(origin, map, what + " must be a mapping (key: value)");
  for (const auto& kv : map) {
    const auto k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(origin, kv.first, "unknown key '" + k + "' in " + what + "; known keys: " + list);
    }
  }
}

void apply_profile(const std::string& origin, const std::string& pname, const YAML::Node& p, QosProfile& q) {
  const std::string ctx = "profile '" + pname + "'";
  check_keys(origin, p, ctx,
             {"base", "reliability", "max_blocking_time", "durability", "history", "depth", "durability_service_depth",
              "deadline", "liveliness", "liveliness_lease", "liveliness_assert", "ownership", "ownership_strength",
              "latency_budget", "lifespan", "max_samples", "max_instances", "max_samples_per_instance"});
  bool service_set = false;
  for (const auto& kv : p) {
    const auto k = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    const std::string key = ctx + ": " + k;
    if (k == "base") continue;
    if (!v.IsScalar()) fail(origin, v, "key '" + key + "' must be a single value");
    if (k == "reliability") {
      q.reliability = pick<Reliability>(
          origin, v, key, {{"best_effort", Reliability::kBestEffort}, {"reliable", Reliability::kReliable}});
    } else if (k == "max_blocking_time") {
      q.max_blocking_time = duration_of(origin, v, key);
    } else if (k == "durability") {
      q.durability = pick<Durability>(
          origin, v, key, {{"volatile", Durability::kVolatile}, {"transient_local", Durability::kTransientLocal}});
    } else if (k == "history") {
      q.history = pick<HistoryKind>(origin, v, key,
                                    {{"keep_last", HistoryKind::kKeepLast}, {"keep_all", HistoryKind::kKeepAll}});
    } else if (k == "depth") {
      q.depth = int_of(origin, v, key, 1, 100000);
    } else if (k == "durability_service_depth") {
      q.durability_service_depth = int_of(origin, v, key, 1, 100000);
      service_set = true;
    } else if (k == "deadline") {
      q.deadline = duration_of(origin, v, key);
    } else if (k == "liveliness") {
      q.liveliness = pick<LivelinessKind>(origin, v, key,
                                          {{"automatic", LivelinessKind::kAutomatic},
                                           {"manual_by_participant", LivelinessKind::kManualByParticipant},
                                           {"manual_by_topic", LivelinessKind::kManualByTopic}});
    } else if (k == "liveliness_lease") {
      q.liveliness_lease = duration_of(origin, v, key);
    } else if (k == "liveliness_assert") {
      q.liveliness_assert = duration_of(origin, v, key);
    } else if (k == "ownership") {
      q.ownership =
          pick<Ownership>(origin, v, key, {{"shared", Ownership::kShared}, {"exclusive", Ownership::kExclusive}});
    } else if (k == "ownership_strength") {
      q.ownership_strength = int_of(origin, v, key, 0, 1000000);
    } else if (k == "latency_budget") {
      q.latency_budget = duration_of(origin, v, key);
    } else if (k == "lifespan") {
      q.lifespan = duration_of(origin, v, key);
    } else if (k == "max_samples") {
      q.max_samples = int_of(origin, v, key, -1, 10000000);
    } else if (k == "max_instances") {
      q.max_instances = int_of(origin, v, key, -1, 10000000);
    } else if (k == "max_samples_per_instance") {
      q.max_samples_per_instance = int_of(origin, v, key, -1, 10000000);
    }
  }
  if (!service_set && p["depth"]) q.durability_service_depth = q.depth;
  if (q.deadline != kInfinite && q.deadline <= Duration::zero()) {
    fail(origin, p, ctx + ": deadline must be positive or infinite");
  }
  if (q.liveliness_assert > Duration::zero()) {
    if (q.liveliness != LivelinessKind::kManualByTopic) {
      fail(origin, p,
           ctx +
               ": liveliness_assert needs liveliness: manual_by_topic (automatic liveliness is "
               "asserted by the vendor itself)");
    }
    if (q.liveliness_assert == kInfinite || q.liveliness_lease == kInfinite ||
        q.liveliness_assert * 2 > q.liveliness_lease) {
      fail(origin, p,
           ctx +
               ": liveliness_assert must be at most half of a finite liveliness_lease (e.g. lease "
               "200ms, assert 50ms)");
    }
  }
  if (q.max_samples > 0 && q.max_samples_per_instance > q.max_samples) {
    fail(origin, p, ctx + ": max_samples_per_instance exceeds max_samples");
  }
  if (q.history == HistoryKind::kKeepLast && q.max_samples_per_instance > 0 && q.depth > q.max_samples_per_instance) {
    fail(origin, p, ctx + ": depth exceeds max_samples_per_instance");
  }
}

}  // namespace

std::optional<Duration> parse_duration(const std::string& text) {
  if (text == "infinite" || text == "inf") return kInfinite;
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(text, &pos);
  } catch (...) {
    return std::nullopt;
  }
  const std::string unit = text.substr(pos);
  double scale = 0;
  if (unit == "s")
    scale = 1e9;
  else if (unit == "ms")
    scale = 1e6;
  else if (unit == "us")
    scale = 1e3;
  else if (unit == "ns")
    scale = 1;
  else
    return std::nullopt;
  if (!std::isfinite(v) || v < 0 || v * scale > 9.0e18) return std::nullopt;
  return Duration(static_cast<std::int64_t>(std::llround(v * scale)));
}

std::string format_duration(Duration d) {
  if (d == kInfinite) return "infinite";
  const auto ns = d.count();
  if (ns % 1000000000 == 0) return std::to_string(ns / 1000000000) + "s";
  if (ns % 1000000 == 0) return std::to_string(ns / 1000000) + "ms";
  if (ns % 1000 == 0) return std::to_string(ns / 1000) + "us";
  return std::to_string(ns) + "ns";
}

bool QosProfile::same_policies(const QosProfile& o) const {
  QosProfile a = *this, b = o;
  a.name.clear();
  b.name.clear();
  a.liveliness_assert = b.liveliness_assert = Duration::zero();  // ours, not the vendor's
  return a == b;
}

std::string QosProfile::describe() const {
  std::ostringstream s;
  s << "reliability: " << (reliability == Reliability::kReliable ? "reliable" : "best_effort")
    << "\nmax_blocking_time: " << format_duration(max_blocking_time)
    << "\ndurability: " << (durability == Durability::kTransientLocal ? "transient_local" : "volatile")
    << "\nhistory: " << (history == HistoryKind::kKeepAll ? "keep_all" : "keep_last") << "\ndepth: " << depth
    << "\ndurability_service_depth: " << durability_service_depth << "\ndeadline: " << format_duration(deadline)
    << "\nliveliness: "
    << (liveliness == LivelinessKind::kAutomatic             ? "automatic"
        : liveliness == LivelinessKind::kManualByParticipant ? "manual_by_participant"
                                                             : "manual_by_topic")
    << "\nliveliness_lease: " << format_duration(liveliness_lease)
    << "\nliveliness_assert: " << format_duration(liveliness_assert)
    << "\nownership: " << (ownership == Ownership::kExclusive ? "exclusive" : "shared")
    << "\nownership_strength: " << ownership_strength << "\nlatency_budget: " << format_duration(latency_budget)
    << "\nlifespan: " << format_duration(lifespan) << "\nmax_samples: " << max_samples
    << "\nmax_instances: " << max_instances << "\nmax_samples_per_instance: " << max_samples_per_instance << "\n";
  return s.str();
}

QosFile QosFile::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(path +
                      ": cannot open the QoS file; pass --qos FILE or set MARC_QOS_FILE "
                      "to an existing file (the default is qos/marc.qos.yaml)");
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), path);
}

QosFile QosFile::parse(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  QosFile f;
  f.origin_ = origin;
  if (!root.IsMap()) throw ConfigError(origin + ":1: a QoS file is a mapping with 'profiles:'");
  refuse_duplicate_keys(root, origin);
  check_keys(origin, root, "the QoS file", {"version", "participant", "profiles", "topics", "security"});
  if (root["version"] && int_of(origin, root["version"], "version", 1, 1) != 1) {
    fail(origin, root["version"], "unsupported version");
  }
  if (const auto p = root["participant"]) {
    check_keys(origin, p, "participant",
               {"interface", "multicast", "peers", "lease_duration", "announcement_period", "heartbeat_period",
                "max_participants_per_host", "receive_buffer"});
    auto& s = f.participant_;
    if (p["interface"]) s.interface = p["interface"].as<std::string>();
    if (p["multicast"]) s.multicast = bool_of(origin, p["multicast"], "participant: multicast");
    if (p["peers"]) {
      if (!p["peers"].IsSequence()) fail(origin, p["peers"], "participant: peers must be a list");
      s.peers.clear();
      for (const auto& e : p["peers"]) s.peers.push_back(e.as<std::string>());
    }
    if (p["lease_duration"]) s.lease_duration = duration_of(origin, p["lease_duration"], "participant: lease_duration");
    if (p["announcement_period"])
      s.announcement_period = duration_of(origin, p["announcement_period"], "participant: announcement_period");
    if (p["heartbeat_period"])
      s.heartbeat_period = duration_of(origin, p["heartbeat_period"], "participant: heartbeat_period");
    if (p["max_participants_per_host"])
      s.max_participants_per_host =
          int_of(origin, p["max_participants_per_host"], "participant: max_participants_per_host", 1, 120);
    if (p["receive_buffer"]) s.receive_buffer = bytes_of(origin, p["receive_buffer"], "participant: receive_buffer");
    if (s.announcement_period >= s.lease_duration) {
      fail(origin, p, "participant: announcement_period must be shorter than lease_duration");
    }
  }
  if (const auto g = root["security"]) {
    check_keys(origin, g, "security", {"discovery", "commands", "streams"});
    auto& gs = f.governance_;
    for (const auto& kv : root) {
      if (kv.first.as<std::string>() == "security") gs.line = kv.first.Mark().line + 1;  // the key's line
    }
    for (auto [key, field] : {std::pair{"discovery", &gs.discovery}, std::pair{"commands", &gs.commands},
                              std::pair{"streams", &gs.streams}}) {
      const YAML::Node v = g[key];
      if (!v) continue;
      *field = pick<std::string>(origin, v, std::string("security: ") + key,
                                 {{"none", "none"}, {"sign", "sign"}, {"encrypt", "encrypt"}});
    }
  }
  const auto profiles = root["profiles"];
  if (!profiles || !profiles.IsMap()) {
    throw ConfigError(origin + ": missing 'profiles:' mapping (profile name -> policies)");
  }
  // Resolve `base:` chains in file order; a base must be defined earlier in the file.
  for (const auto& kv : profiles) {
    const auto name = kv.first.as<std::string>();
    if (f.profiles_.count(name)) fail(origin, kv.first, "profile '" + name + "' defined twice");
    QosProfile q;
    if (kv.second.IsMap() && kv.second["base"]) {
      const auto base = kv.second["base"].as<std::string>();
      auto it = f.profiles_.find(base);
      if (it == f.profiles_.end()) {
        fail(origin, kv.second["base"], "profile '" + name + "': base '" + base + "' is not defined above it");
      }
      q = it->second;
    }
    apply_profile(origin, name, kv.second, q);
    q.name = name;
    f.profiles_[name] = q;
  }
  if (const auto topics = root["topics"]) {
    if (!topics.IsMap()) fail(origin, topics, "'topics:' must map topic names to profile names");
    const auto known = [&](const std::string& topic, const YAML::Node& n) {
      auto prof = n.as<std::string>();
      if (!f.profiles_.count(prof)) {
        fail(origin, n, "topic '" + topic + "': unknown profile '" + prof + "'");
      }
      return prof;
    };
    for (const auto& kv : topics) {
      const auto topic = kv.first.as<std::string>();
      if (kv.second.IsScalar()) {
        f.topics_[topic] = known(topic, kv.second);
        continue;
      }
      // {writer: A, reader: B}: the writers offer A, a plain reader asks B, which A must satisfy.
      if (!kv.second.IsMap() || !kv.second["writer"] || !kv.second["reader"] || kv.second.size() != 2) {
        fail(origin, kv.second, "topic '" + topic + "': give a profile name, or {writer: PROFILE, reader: PROFILE}");
      }
      const auto w = known(topic, kv.second["writer"]);
      const auto r = known(topic, kv.second["reader"]);
      if (const char* policy = unmet_request(f.profiles_.at(w), f.profiles_.at(r))) {
        fail(origin, kv.second["reader"],
             "topic '" + topic + "': reader profile '" + r + "' asks for more (" + policy + ") than writer profile '" +
                 w + "' offers: its readers would never match; weaken the reader's or strengthen the writer's");
      }
      f.topics_[topic] = w;
      if (r != w) f.reader_topics_[topic] = r;
    }
  }
  return f;
}

std::string QosFile::default_path() {
  if (const char* env = std::getenv("MARC_QOS_FILE"); env && *env) return env;
  if (auto installed = installed_data("qos/marc.qos.yaml")) return *installed;
#ifdef MARC_SOURCE_QOS_FILE
  if (std::filesystem::exists(MARC_SOURCE_QOS_FILE)) return MARC_SOURCE_QOS_FILE;
#endif
  return "qos/marc.qos.yaml";
}

const QosProfile& QosFile::profile(const std::string& name) const {
  auto it = profiles_.find(name);
  if (it == profiles_.end()) {
    std::string list;
    for (const auto& [n, p] : profiles_) list += (list.empty() ? "" : ", ") + n;
    throw ConfigError(origin_ + ": unknown QoS profile '" + name + "'; defined: " + list);
  }
  return it->second;
}

namespace {
int rank(Reliability r) { return r == Reliability::kReliable ? 1 : 0; }
int rank(Durability d) { return d == Durability::kTransientLocal ? 1 : 0; }
int rank(LivelinessKind k) {
  return k == LivelinessKind::kAutomatic ? 0 : k == LivelinessKind::kManualByParticipant ? 1 : 2;
}
}  // namespace

const char* unmet_request(const QosProfile& w, const QosProfile& r) {
  if (rank(w.reliability) < rank(r.reliability)) return "reliability";
  if (rank(w.durability) < rank(r.durability)) return "durability";
  if (w.deadline > r.deadline) return "deadline";
  if (rank(w.liveliness) < rank(r.liveliness) || w.liveliness_lease > r.liveliness_lease) {
    return "liveliness";
  }
  if (w.ownership != r.ownership) return "ownership";
  if (w.latency_budget > r.latency_budget) return "latency_budget";
  return nullptr;
}

const QosProfile& QosFile::reader_profile_for_topic(const std::string& topic) const {
  auto it = reader_topics_.find(topic);
  return it == reader_topics_.end() ? profile_for_topic(topic) : profile(it->second);
}

const QosProfile& QosFile::profile_for_topic(const std::string& topic) const {
  auto it = topics_.find(topic);
  if (it == topics_.end()) {
    throw ConfigError(origin_ + ": topic '" + topic + "' has no profile; add it under 'topics:' in the QoS file");
  }
  return profile(it->second);
}

}  // namespace marc::bus
