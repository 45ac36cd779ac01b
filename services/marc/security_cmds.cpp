// marc security init | create | check | grants: the DDS Security keystore (services/security).
#include <algorithm>
#include <cstdio>
#include <ctime>
#include <optional>
#include <set>
#include <stdexcept>

#include "cli.hpp"
#include "marc/bus/qos.hpp"
#include "marc/launch/system.hpp"
#include "marc/security/keystore.hpp"

namespace marc::cli {
namespace {

struct SecurityArgs {
  std::string dir;
  std::string system;
  std::string name = "marc";
  int days = 365;
  // Default: the QoS file's `security:` section (--qos, else the default file).
  std::optional<std::string> streams, commands, discovery;
  std::string qos_file;
  std::vector<std::string> vendors{"cyclonedds", "fastdds"};
};

// The identities a system needs: its processes (standbys included) with their roles, the
// supervisor's mission participant, and the tools an operator runs against it.
std::vector<security::Enclave> enclaves_of(const launch::SystemSpec& spec) {
  std::vector<security::Enclave> out;
  std::set<std::string> seen;
  const auto& roles = security::roles();
  for (const auto& p : spec.processes) {
    if (std::find(roles.begin(), roles.end(), p.role) == roles.end()) {
      throw bus::ConfigError(spec.origin + ":" + std::to_string(p.line) + ": process " + p.name + " has role '" +
                             p.role + "', which has no row in the grants table (`marc security grants`); " +
                             "give it one of the roles there");
    }
    if (seen.insert(p.name).second) out.push_back({p.name, p.role});
  }
  for (const security::Enclave& t : std::initializer_list<security::Enclave>{{"launch", "launch"},
                                                                             {"marc-operator", "operator"},
                                                                             {"marc-topic", "observer"},
                                                                             {"marc-record", "observer"}}) {
    if (seen.insert(t.name).second) out.push_back(t);
  }
  return out;
}

std::vector<security::Enclave> enclaves_of(const std::string& system) {
  return enclaves_of(launch::load_system(launch::resolve_system(system)));
}

std::vector<bus::Vendor> vendors_of(const std::vector<std::string>& names) {
  std::vector<bus::Vendor> v;
  for (const auto& n : names) {
    const auto x = bus::parse_vendor(n, "--vendor");
    if (x == bus::Vendor::kMemory) throw bus::ConfigError("--vendor: memory has no DDS Security");
    v.push_back(x);
  }
  return v;
}

int cmd_create(const SecurityArgs& a) {
  security::CreateOptions o;
  o.validity.days = a.days;
  o.vendors = vendors_of(a.vendors);
  const auto qos = bus::QosFile::load(a.qos_file.empty() ? bus::QosFile::default_path() : a.qos_file);
  const auto& g = qos.governance();
  const std::string from = g.line ? qos.origin() + ":" + std::to_string(g.line) + " (security:)" : qos.origin();
  const std::string streams = a.streams.value_or(g.streams), commands = a.commands.value_or(g.commands),
                    discovery = a.discovery.value_or(g.discovery);
  try {
    o.governance.streams = security::parse_protection(streams, a.streams ? "--streams" : from);
    o.governance.commands = security::parse_protection(commands, a.commands ? "--commands" : from);
    o.governance.discovery = o.governance.liveliness =
        security::parse_protection(discovery, a.discovery ? "--discovery" : from);
  } catch (const std::invalid_argument& e) {
    throw bus::ConfigError(e.what());
  }
  const bool fast = std::find(o.vendors.begin(), o.vendors.end(), bus::Vendor::kFastDds) != o.vendors.end();
  if (fast &&
      (o.governance.streams == security::Protection::kSign || o.governance.commands == security::Protection::kSign)) {
    // Measured (docs/security.md): fbl-lockstep on Fast DDS made 0 steps, its readers logging
    // "Error decoding encoded payload" for every sample.
    throw bus::ConfigError(
        std::string(a.streams || a.commands ? "--streams/--commands" : from + ": streams/commands") +
        " sign: Fast DDS 2.9.1's readers cannot decode SIGN-protected samples (a Fast DDS "
        "mission made 0 steps); use encrypt (it costs the same, docs/security.md), or --vendor cyclonedds only");
  }
  const auto enclaves = enclaves_of(a.system);
  for (const auto& line : security::create(a.dir, enclaves, o)) std::printf("made %s\n", line.c_str());
  std::printf("%zu identities for %s, signed governance (from %s): streams %s, commands %s, discovery %s\n",
              enclaves.size() * o.vendors.size(), a.system.c_str(),
              a.streams || a.commands || a.discovery ? "the options and the QoS file" : from.c_str(), streams.c_str(),
              commands.c_str(), discovery.c_str());
  return 0;
}

int cmd_check(const SecurityArgs& a) {
  const auto enclaves = enclaves_of(a.system);
  const auto problems = security::check(a.dir, enclaves, std::time(nullptr), vendors_of(a.vendors));
  for (const auto& p : problems) {
    std::fprintf(stderr, "security check: %s: %s; fix: %s\n", p.file.c_str(), p.what.c_str(), p.fix.c_str());
  }
  if (!problems.empty()) {
    std::fprintf(stderr, "security check: %zu problem(s) in %s for %s\n", problems.size(), a.dir.c_str(),
                 a.system.c_str());
    return 1;
  }
  std::printf("security check: %s has every file the %zu processes and tools of %s need, valid now\n", a.dir.c_str(),
              enclaves.size(), a.system.c_str());
  return 0;
}

void cmd_grants() {
  std::printf("%-30s %-8s %-40s %s\n", "topic", "class", "writers", "readers (and operator, observer, launch)");
  for (const auto& t : security::topic_grants()) {
    std::string w, r;
    for (auto x : t.writers) w += (w.empty() ? "" : " ") + std::string(x);
    for (auto x : t.readers) r += (r.empty() ? "" : " ") + std::string(x);
    std::printf("%-30s %-8s %-40s %s\n", std::string(t.topic).c_str(),
                t.cls == security::TopicClass::kStream ? "stream" : "command", w.c_str(), r.empty() ? "-" : r.c_str());
  }
}

}  // namespace

void check_keystore(const launch::SystemSpec& spec, const std::optional<std::string>& dds) {
  (void)enclaves_of(spec);  // every process's role has grants (else an error naming the process)
  // The mission's identity; the tools' are the operator's business.
  std::vector<security::Enclave> need{{"launch", "launch"}};
  std::set<std::string> vendors;
  for (const auto& p : spec.processes) {
    need.push_back({p.name, p.role});
    vendors.insert(dds ? *dds : (p.dds.empty() ? spec.dds : p.dds));
  }
  vendors.insert(dds ? *dds : spec.dds);  // the mission's
  std::string report;
  int n = 0;
  for (const auto& v : vendors) {
    for (const auto& p : security::check(spec.keystore, need, std::time(nullptr), {bus::parse_vendor(v)})) {
      if (++n <= 5) report += "\n  " + p.file + ": " + p.what + " (fix: " + p.fix + ")";
    }
  }
  if (n > 0) {
    throw bus::ConfigError(spec.origin + ": security: the keystore " + spec.keystore + " is not ready for " +
                           spec.name + " (" + std::to_string(n) + " problem(s)):" + report);
  }
}

void add_security_commands(CLI::App& app, int& exit_code) {
  auto* sec = app.add_subcommand("security", "DDS Security: a keystore, an identity per process, least privilege");
  sec->require_subcommand(1);
  auto a = std::make_shared<SecurityArgs>();
  auto* init = sec->add_subcommand("init", "make DIR's identity CA and permissions CA (never replaces one)");
  init->add_option("DIR", a->dir, "keystore directory")->required();
  init->add_option("--name", a->name, "the CAs' common name prefix")->capture_default_str();
  init->callback([a] {
    security::init(a->dir, a->name);
    std::printf("keystore %s: identity CA and permissions CA made (keys in %s/private, mode 0600)\n", a->dir.c_str(),
                a->dir.c_str());
  });
  auto* create = sec->add_subcommand(
      "create", "an identity per process of SYSTEM and vendor, and per tool; permissions from the grants table");
  create->add_option("DIR", a->dir, "keystore directory (made by init)")->required();
  create->add_option("SYSTEM", a->system, "SYSTEM.yaml or a shipped system name")->required();
  create->add_option("--days", a->days, "validity of the certificates and permissions")
      ->check(CLI::Range(1, 3650))
      ->capture_default_str();
  create->add_option("--qos", a->qos_file,
                     "QoS file whose security: section gives the protections (default: $MARC_QOS_FILE, else "
                     "qos/marc.qos.yaml)");
  create->add_option("--streams", a->streams,
                     "protection of the 100 Hz topics: none | sign | encrypt (default: the QoS file's)");
  create->add_option("--commands", a->commands, "protection of commands and configuration (default: the QoS file's)");
  create->add_option("--discovery", a->discovery, "protection of discovery and liveliness (default: the QoS file's)");
  create->add_option("--vendor", a->vendors, "the vendors to make identities for")->capture_default_str();
  create->callback([a, &exit_code] { exit_code = cmd_create(*a); });
  auto* check = sec->add_subcommand(
      "check", "chains, validity, keys, signatures: exit 0 only when every process of SYSTEM has what it needs");
  check->add_option("DIR", a->dir, "keystore directory")->required();
  check->add_option("SYSTEM", a->system, "SYSTEM.yaml or a shipped system name")->required();
  check->add_option("--vendor", a->vendors, "the vendors to check")->capture_default_str();
  check->callback([a, &exit_code] { exit_code = cmd_check(*a); });
  auto* grants = sec->add_subcommand("grants", "the table of who may write and read each topic");
  grants->callback([] { cmd_grants(); });
}

}  // namespace marc::cli
