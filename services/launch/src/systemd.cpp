#include "marc/launch/systemd.hpp"

#include <algorithm>
#include <cstdio>

namespace marc::launch {

std::string systemd_word(const std::string& arg) {
  std::string body;
  bool quote = arg.empty();
  for (char ch : arg) {
    switch (ch) {
      case '%':
        body += "%%";
        break;
      case '$':
        body += "$$";
        break;
      case '"':
        body += "\\\"";
        quote = true;
        break;
      case '\\':
        body += "\\\\";
        quote = true;
        break;
      case ' ':
      case '\t':
      case '\'':
      case ';':
        body += ch;
        quote = true;
        break;
      default:
        body += ch;
    }
  }
  return quote ? "\"" + body + "\"" : body;
}

namespace {

std::string unit_of(const std::string& system, const std::string& process) {
  return "marc-" + system + "-" + process + ".service";
}

std::string exec_line(const std::vector<std::string>& argv) {
  std::string line;
  for (const auto& a : argv) line += (line.empty() ? "" : " ") + systemd_word(a);
  return line;
}

std::string header(const std::string& what) {
  return "# " + what +
         "\n# Written by `marc launch --emit-systemd` (marc " MARC_VERSION
         "); regenerate it after a change of the system file.\n";
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

std::map<std::string, std::string> systemd_units(const Supervisor& sup, const std::string& host,
                                                 const std::string& marc_bin) {
  const SystemSpec& spec = sup.spec();
  const std::string target = "marc-" + spec.name + ".target";
  std::map<std::string, std::string> out;
  std::string wants, navigator_unit;
  for (const auto& c : sup.children()) {
    const std::string unit = unit_of(spec.name, c.spec.name);
    if (c.spec.role == "navigator") navigator_unit = unit;
    wants += " " + unit;
    std::string u = header(unit + ": " + c.spec.name + " of system " + spec.name + " (" + spec.origin + ")");
    u += "[Unit]\nDescription=marc " + spec.name + ": " + c.spec.name + " (" + c.spec.role + ", " + c.vendor +
         ", domain " + std::to_string(c.domain) + ")\n";
    u += "PartOf=" + target + "\nAfter=network-online.target\nWants=network-online.target\n";
    if (c.spec.respawn == Respawn::kOnFailure) {
      // The supervisor's budget: max_restarts quick restarts, then it gives up (a run of 10 s
      // resets the count there; systemd counts starts within the interval).
      u += "StartLimitIntervalSec=10\nStartLimitBurst=" + std::to_string(c.spec.max_restarts + 1) + "\n";
    }
    u += "\n[Service]\nType=simple\n";
    u += "Environment=MARC_LAUNCH_ID=" + spec.name + "-%b\n";
    u += "ExecStart=" + exec_line(sup.command_of(c)) + "\n";
    if (c.spec.respawn == Respawn::kOnFailure) {
      u +=
          "Restart=on-failure\nRestartSec=" + std::to_string(std::max<long long>(c.spec.backoff.count(), 100)) + "ms\n";
      // Exit code 2 is a configuration error: the same files fail the same way (the supervisor
      // does not restart it either).
      u += "RestartPreventExitStatus=2\n";
    } else {
      u += "Restart=no\n";
    }
    if (c.spec.rt_priority > 0) {
      u += "CPUSchedulingPolicy=fifo\nCPUSchedulingPriority=" + std::to_string(c.spec.rt_priority) + "\n";
    }
    u += "KillSignal=SIGTERM\nTimeoutStopSec=10\n";
    u += "\n[Install]\nWantedBy=" + target + "\n";
    out[unit] = std::move(u);
  }
  const auto& m = spec.mission;
  if (m.goal && m.host == host) {
    const std::string unit = "marc-" + spec.name + "-mission.service";
    wants += " " + unit;
    // On the vendor and domain of the host's first process (the system's when it has none).
    const std::string vendor = sup.children().empty() ? spec.dds : sup.children().front().vendor;
    const int domain = sup.children().empty() ? spec.domain : sup.children().front().domain;
    std::vector<std::string> argv{marc_bin,
                                  "goal",
                                  number(m.goal->first),
                                  number(m.goal->second),
                                  "--tolerance",
                                  number(m.tolerance),
                                  "--dds",
                                  vendor,
                                  "--domain",
                                  std::to_string(domain),
                                  "--wait",
                                  "120"};
    std::string u = header(unit + ": the mission of system " + spec.name + " (its goal, once per boot)");
    u += "[Unit]\nDescription=marc " + spec.name + ": mission goal (" + number(m.goal->first) + ", " +
         number(m.goal->second) + ") m\nPartOf=" + target + "\n";
    if (!navigator_unit.empty()) u += "After=" + navigator_unit + "\nWants=" + navigator_unit + "\n";
    u += "\n[Service]\nType=oneshot\nRemainAfterExit=yes\nExecStart=" + exec_line(argv) + "\n";
    u += "\n[Install]\nWantedBy=" + target + "\n";
    out[unit] = std::move(u);
  }
  std::string t = header(target + ": the share of system " + spec.name + " that runs on this host");
  t += "[Unit]\nDescription=marc system " + spec.name + ", host " + host + " (" + spec.origin + ")\n";
  if (!wants.empty()) t += "Wants=" + wants.substr(1) + "\n";
  t += "\n[Install]\nWantedBy=multi-user.target\n";
  out[target] = std::move(t);
  return out;
}

}  // namespace marc::launch
