#include "marc/launch/system.hpp"
#include "marc/base/paths.hpp"

#include "marc/bus/yaml_keys.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "marc/bus/qos.hpp"

namespace marc::launch {
namespace {

// Reads one mapping with the keys it knows; anything else is an error naming the known keys.
class Map {
 public:
  Map(const std::string& origin, const YAML::Node& n, std::string what, const std::set<std::string>& known)
      : origin_(origin), n_(n), what_(std::move(what)) {
    if (!n.IsMap()) fail(n, what_ + " must be a mapping");
    for (const auto& kv : n) {
      const auto k = kv.first.as<std::string>();
      if (!known.count(k)) {
        std::string list;
        for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
        fail(kv.first, "unknown key '" + k + "' in " + what_ + "; known: " + list);
      }
    }
  }
  [[noreturn]] void fail(const YAML::Node& at, const std::string& msg) const {
    throw bus::ConfigError(origin_ + ":" + std::to_string(at.Mark().line + 1) + ": " + msg);
  }
  bool has(const char* k) const { return static_cast<bool>(n_[k]); }
  YAML::Node node(const char* k) const { return n_[k]; }
  std::string str(const char* k, std::string def = {}) const {
    const auto v = n_[k];
    if (!v) return def;
    if (!v.IsScalar()) fail(v, "key '" + std::string(k) + "' in " + what_ + " must be a string");
    return v.as<std::string>();
  }
  long long integer(const char* k, long long def, long long lo, long long hi) const {
    const auto v = n_[k];
    if (!v) return def;
    long long x = 0;
    if (!v.IsScalar() || !YAML::convert<long long>::decode(v, x) || x < lo || x > hi) {
      fail(v, "key '" + std::string(k) + "' in " + what_ + " must be an integer in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
    }
    return x;
  }
  double number(const char* k, double def, double lo, double hi) const {
    const auto v = n_[k];
    if (!v) return def;
    double x = 0;
    if (!v.IsScalar() || !YAML::convert<double>::decode(v, x) || !(x >= lo && x <= hi)) {
      fail(v, "key '" + std::string(k) + "' in " + what_ + " must be a number in [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
    }
    return x;
  }
  Millis duration(const char* k, Millis def) const {
    const auto v = n_[k];
    if (!v) return def;
    const auto d = v.IsScalar() ? bus::parse_duration(v.as<std::string>()) : std::nullopt;
    if (!d || *d == bus::kInfinite) {
      fail(v, "key '" + std::string(k) + "' in " + what_ + " must be a duration such as 500ms or 2s");
    }
    return std::chrono::duration_cast<Millis>(*d);
  }
  std::string choice(const char* k, const std::string& def, const std::vector<std::string>& ok) const {
    auto s = str(k, def);
    for (const auto& o : ok) {
      if (o == s) return s;
    }
    std::string list;
    for (const auto& o : ok) list += (list.empty() ? "" : " | ") + o;
    fail(n_[k], "key '" + std::string(k) + "' in " + what_ + ": '" + s + "' is not one of " + list);
  }

 private:
  const std::string& origin_;
  YAML::Node n_;
  std::string what_;
};

const std::vector<std::string> kVendors{"fastdds", "cyclonedds"};

bool is_argument_name(const std::string& n) {
  if (n.empty() || std::isdigit(static_cast<unsigned char>(n[0]))) return false;
  return std::all_of(n.begin(), n.end(),
                     [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

std::string fmt_line(const std::string& name, const std::string& from, const std::string& help) {
  char b[512];
  std::snprintf(b, sizeof b, "%-18s %-40s %s\n", name.c_str(), from.c_str(), help.c_str());
  return b;
}

}  // namespace

SystemSpec parse_system(const std::string& text, const std::string& origin) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw bus::ConfigError(origin + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw bus::ConfigError(origin + ":1: a system file is a mapping with 'processes:'");
  bus::refuse_duplicate_keys(root, origin);
  Map top(origin, root, "the system",
          {"version", "name", "domain", "dds", "clock", "qos", "security", "hosts", "processes", "mission", "args"});
  SystemSpec s;
  s.origin = origin;
  if (top.integer("version", 1, 1, 1) != 1) top.fail(root["version"], "version must be 1");
  s.name = top.str("name", std::filesystem::path(origin).stem().string());
  s.domain = static_cast<int>(top.integer("domain", 0, 0, 232));
  s.dds = top.choice("dds", "cyclonedds", kVendors);
  s.clock = top.choice("clock", "realtime", {"realtime", "lockstep"});
  s.qos = top.str("qos");
  if (top.has("security")) {
    Map sec(origin, top.node("security"), "security", {"keystore", "enabled"});
    const std::string ks = sec.str("keystore");
    if (ks.empty())
      sec.fail(top.node("security"), "key 'keystore' is required: the directory `marc security init` made");
    if (sec.choice("enabled", "true", {"true", "false"}) == "true") {
      const std::filesystem::path p(ks);
      s.keystore = p.is_absolute() ? p.string() : (std::filesystem::absolute(origin).parent_path() / p).string();
    }
  }
  s.hosts["local"] = HostSpec{"local", ""};
  if (top.has("hosts")) {
    const auto hn = top.node("hosts");
    if (!hn.IsMap()) top.fail(hn, "key 'hosts' must map host names to {netns: NAME, iface: IFACE}");
    for (const auto& kv : hn) {
      const auto name = kv.first.as<std::string>();
      Map h(origin, kv.second.IsNull() ? YAML::Node(YAML::NodeType::Map) : kv.second, "host '" + name + "'",
            {"netns", "iface"});
      s.hosts[name] = HostSpec{name, h.str("netns"), h.str("iface")};
    }
  }
  const auto pn = top.node("processes");
  if (!pn || !pn.IsSequence() || pn.size() == 0) {
    top.fail(pn ? pn : root, "key 'processes' must be a non-empty list of {name, role, ...}");
  }
  std::set<std::string> names;
  for (const auto& item : pn) {
    Map p(origin, item, "a process",
          {"name", "role", "exec", "args", "dds", "domain", "qos", "host", "respawn", "backoff", "max_backoff",
           "max_restarts", "standby", "standby_host", "handback", "rt_priority"});
    ProcessSpec ps;
    ps.line = item.Mark().line + 1;
    ps.role = p.str("role");
    if (ps.role.empty())
      p.fail(item, "a process needs 'role:' (plant, estimator, navigator, fbl, planner, monitor, control)");
    ps.name = p.str("name", ps.role);
    if (!names.insert(ps.name).second) {
      p.fail(item["name"] ? item["name"] : static_cast<const YAML::Node&>(item),
             "process name '" + ps.name + "' is used twice; names are agent ids and must be unique");
    }
    ps.exec = p.str("exec");
    if (p.has("args")) {
      const auto a = p.node("args");
      if (!a.IsSequence()) p.fail(a, "key 'args' must be a list of strings, e.g. [--case, \"2\"]");
      for (const auto& x : a) ps.args.push_back(x.as<std::string>());
    }
    ps.dds = p.has("dds") ? p.choice("dds", "", kVendors) : "";
    if (p.has("domain")) ps.domain = static_cast<int>(p.integer("domain", 0, 0, 232));
    ps.qos = p.str("qos");
    ps.host = p.str("host", "local");
    if (!s.hosts.count(ps.host)) {
      p.fail(item["host"], "host '" + ps.host + "' is not defined under 'hosts:'");
    }
    ps.respawn =
        p.choice("respawn", "never", {"never", "on-failure"}) == "never" ? Respawn::kNever : Respawn::kOnFailure;
    ps.backoff = p.duration("backoff", ps.backoff);
    ps.max_backoff = p.duration("max_backoff", ps.max_backoff);
    ps.max_restarts = static_cast<int>(p.integer("max_restarts", ps.max_restarts, 0, 1000));
    ps.rt_priority = static_cast<int>(p.integer("rt_priority", 0, 0, 99));
    auto flag = [&](const char* k, bool def) {
      if (!p.has(k)) return def;
      const auto v = p.str(k);
      if (v != "true" && v != "false") p.fail(item[k], std::string("key '") + k + "' must be true or false");
      return v == "true";
    };
    ps.standby = flag("standby", false);
    ps.handback = flag("handback", true);
    if (ps.standby && ps.role != "control" && ps.role != "planner") {
      p.fail(item["standby"],
             "'standby: true' is built for control agents and the planner (role control or "
             "planner), not '" +
                 ps.role + "'");
    }
    if (p.has("standby_host")) {
      ps.standby_host = p.str("standby_host");
      if (!ps.standby) p.fail(item["standby_host"], "'standby_host' needs 'standby: true' in the same process");
      if (!s.hosts.count(ps.standby_host)) {
        p.fail(item["standby_host"], "host '" + ps.standby_host + "' is not defined under 'hosts:'");
      }
    }
    if (ps.standby) {
      ProcessSpec sb = ps;
      sb.name = ps.name + ".standby";
      sb.standby = false;
      sb.standby_of = ps.name;
      if (!ps.standby_host.empty()) sb.host = ps.standby_host;
      sb.args.insert(sb.args.end(), {"--strength", "50"});
      if (ps.role == "planner") {
        // The pair know each other; the standby keeps its own memory (mirrored from the topics),
        // beside the primary's: <file>.standby.
        ps.args.insert(ps.args.end(), {"--peer", sb.name});
        sb.args.insert(sb.args.end(), {"--peer", ps.name});
        for (std::size_t i = 0; i + 1 < sb.args.size(); ++i) {
          if (sb.args[i] == "--memory") sb.args[i + 1] += ".standby";
        }
      }
      if (!names.insert(sb.name).second) p.fail(item, "process name '" + sb.name + "' is used twice");
      s.processes.push_back(std::move(ps));
      s.processes.push_back(std::move(sb));
      continue;
    }
    s.processes.push_back(std::move(ps));
  }
  if (top.has("mission")) {
    Map m(origin, top.node("mission"), "the mission", {"goal", "track", "tolerance", "timeout", "host"});
    if (m.has("goal")) {
      const auto g = m.node("goal");
      double x = 0, y = 0;
      if (!g.IsSequence() || g.size() != 2 || !YAML::convert<double>::decode(g[0], x) ||
          !YAML::convert<double>::decode(g[1], y) || !(std::abs(x) <= 1e5) || !(std::abs(y) <= 1e5)) {
        m.fail(g, "key 'goal' must be [X, Y] in metres, each a number within +-1e5");
      }
      s.mission.goal = std::make_pair(x, y);
    }
    if (m.has("track")) {
      if (m.has("goal")) m.fail(m.node("track"), "key 'track' and key 'goal' are both given: a mission has one task");
      try {
        s.mission.track = plant::parse_track(m.str("track"));
      } catch (const std::invalid_argument& e) {
        m.fail(m.node("track"), std::string("key 'track': ") + e.what());
      }
      for (const auto& p : s.processes) {
        if (p.role == "navigator" && std::find(p.args.begin(), p.args.end(), "--track") != p.args.end()) {
          m.fail(m.node("track"), "process '" + p.name +
                                      "' has its own --track: the mission's track is passed to every navigator; "
                                      "remove one of the two");
        }
      }
    }
    s.mission.tolerance = m.number("tolerance", 0.25, 0.01, 100.0);
    s.mission.timeout = m.duration("timeout", s.mission.timeout);
    s.mission.host = m.str("host", "local");
    if (!s.hosts.count(s.mission.host)) m.fail(m.node("host"), "host '" + s.mission.host + "' is not defined");
  }
  if (top.has("args")) {
    const auto an = top.node("args");
    if (!an.IsMap()) top.fail(an, "key 'args' must map argument names to {default: VALUE, help: TEXT}");
    for (const auto& kv : an) {
      const auto name = kv.first.as<std::string>();
      if (!is_argument_name(name)) {
        top.fail(kv.first, "argument '" + name + "': a name is letters, digits and '_', not starting with a digit");
      }
      ArgSpec a;
      a.name = name;
      a.line = kv.first.Mark().line + 1;
      if (kv.second.IsScalar()) {
        a.default_value = kv.second.as<std::string>();
      } else if (!kv.second.IsNull()) {
        Map m(origin, kv.second, "argument '" + name + "'", {"default", "help"});
        if (m.has("default")) a.default_value = m.str("default");
        a.help = m.str("help");
      }
      s.args[name] = std::move(a);
    }
  }
  // The ${NAME}s the processes use: each one an argument (declared or not).
  for (const auto& p : s.processes) {
    for (const auto& arg : p.args) {
      for (auto i = arg.find("${"); i != std::string::npos; i = arg.find("${", i + 2)) {
        const auto end = arg.find('}', i + 2);
        if (end == std::string::npos) break;
        const auto name = arg.substr(i + 2, end - i - 2);
        if (!s.args.count(name)) s.args[name] = ArgSpec{name, std::nullopt, "", std::nullopt, 0};
      }
    }
  }
  return s;
}

void set_argument(SystemSpec& s, const std::string& text) {
  const auto eq = text.find('=');
  const std::string name = text.substr(0, eq);
  if (eq == std::string::npos || !is_argument_name(name)) {
    throw bus::ConfigError("--set '" + text + "': give NAME=VALUE (a name is letters, digits and '_')");
  }
  auto it = s.args.find(name);
  if (it == s.args.end()) {
    std::string list;
    for (const auto& [n, a] : s.args) list += (list.empty() ? "" : ", ") + n;
    throw bus::ConfigError("--set " + name + ": system '" + s.name + "' (" + s.origin + ") has no argument " + name +
                           "; its arguments: " + (list.empty() ? "none" : list) + " (marc launch " + s.name +
                           " --show-args)");
  }
  it->second.set = text.substr(eq + 1);
}

void set_goal(SystemSpec& s, const std::string& text) {
  const auto comma = text.find(',');
  double xy[2] = {0, 0};
  bool ok = comma != std::string::npos && text.find(',', comma + 1) == std::string::npos;
  for (int i = 0; ok && i < 2; ++i) {
    const std::string part = i == 0 ? text.substr(0, comma) : text.substr(comma + 1);
    char* end = nullptr;
    xy[i] = std::strtod(part.c_str(), &end);
    ok = !part.empty() && end == part.c_str() + part.size() && std::abs(xy[i]) <= 1e5;
  }
  if (!ok)
    throw bus::ConfigError("--goal '" + text + "': give X,Y in metres, each a number within +-1e5 (e.g. --goal 20,20)");
  for (const auto& p : s.processes) {
    if (p.role == "navigator" && std::find(p.args.begin(), p.args.end(), "--track") != p.args.end()) {
      throw bus::ConfigError("--goal " + text + ": navigator '" + p.name + "' of system '" + s.name + "' (" + s.origin +
                             ") tracks its own trajectory (--track in its args) and would ignore a goal");
    }
  }
  s.mission.track.reset();
  s.mission.goal = std::make_pair(xy[0], xy[1]);
}

std::optional<std::string> argument_value(const SystemSpec& s, const std::string& name) {
  const auto it = s.args.find(name);
  if (it != s.args.end() && it->second.set) return it->second.set;
  if (const char* v = std::getenv(name.c_str())) return std::string(v);
  if (it != s.args.end() && it->second.default_value) return it->second.default_value;
  return std::nullopt;
}

std::string describe_arguments(const SystemSpec& s) {
  std::string out;
  for (const auto& [name, a] : s.args) {
    std::string from;
    if (a.set) {
      from = "= " + *a.set + " (--set)";
    } else if (const char* v = std::getenv(name.c_str())) {
      from = "= " + std::string(v) + " (environment)";
    } else if (a.default_value) {
      from = "= " + *a.default_value + " (default)";
    } else {
      from = "required: --set " + name + "=VALUE";
    }
    out += fmt_line(name, from, a.help.empty() && a.line == 0 ? "(used, not declared under args:)" : a.help);
  }
  return out.empty() ? "no arguments\n" : out;
}

SystemSpec load_system(const std::string& path) {
  std::ifstream f(path);
  if (!f) {
    std::string list;
    for (const auto& n : shipped_systems()) list += (list.empty() ? "" : ", ") + n;
    throw bus::ConfigError(path + ": cannot open the system file; give a path or a shipped system: " + list);
  }
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_system(ss.str(), path);
}

namespace {
std::string systems_dir() {
  if (const char* d = std::getenv("MARC_SYSTEMS_DIR"); d && *d) return d;
  if (auto installed = installed_data("systems")) return *installed;
#ifdef MARC_SOURCE_SYSTEMS_DIR
  return MARC_SOURCE_SYSTEMS_DIR;
#else
  return "services/launch/systems";
#endif
}
}  // namespace

std::vector<std::string> shipped_systems() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(systems_dir(), ec)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string resolve_system(const std::string& name_or_path) {
  if (std::filesystem::exists(name_or_path)) return name_or_path;
  auto shipped = systems_dir() + "/" + name_or_path + ".yaml";
  if (std::filesystem::exists(shipped)) return shipped;
  return name_or_path;  // load_system reports it with the list
}

}  // namespace marc::launch
