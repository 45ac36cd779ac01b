// marc_security_rogue: a participant of its own process that tries what a rogue would on a
// domain (tests/integration/security_test.cpp: a secure one; writer_roles_test.cpp: a plain one):
// every 100 ms a goal far away, a shutdown command "from the planner", all motors off; full torque
// on every wheel for the step of every estimate it reads, as it reads it. Until the --stop file
// exists (at most --max-seconds), then prints
//   rogue matched M read R written W refused "..."
// M: the most endpoints any of its writers and its reader was matched with.
//   --keystore K --enclave E: the identity E of keystore K (none: a plain participant)
//   --forge-from K2: permissions CA, governance and permissions of E from keystore K2
//   --name N --role R: its participant's name (default planner, a real process's) and role
//     (default: the one the name implies, bus::role_of)
//   --wheel-strength S: the ownership strength of its wheel-command writer (default: the QoS
//     file's, the agents' 100); --wheel-reliable 1: a reliable one (a lockstep plant's wheel
//     reader is reliable: the QoS file's best-effort writer does not match it)
//   --write 0: only match and read (a legitimate identity that must not change the mission)
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "marc/bus/bus.hpp"
#include "marc/bus/security.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"

using namespace marc;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  std::string dds = "cyclonedds", keystore, enclave, forge_from, stop, name = "planner", role;
  int domain = 0, max_seconds = 60, wheel_strength = -1;
  bool wheel_reliable = false;
  bool write = true;
  if (argc % 2 == 0) {
    std::fprintf(stderr, "rogue: options come in pairs (--name value); %s has no value\n", argv[argc - 1]);
    return 2;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--dds")
      dds = v;
    else if (k == "--domain")
      domain = std::stoi(v);
    else if (k == "--keystore")
      keystore = v;
    else if (k == "--enclave")
      enclave = v;
    else if (k == "--forge-from")
      forge_from = v;
    else if (k == "--stop")
      stop = v;
    else if (k == "--max-seconds")
      max_seconds = std::stoi(v);
    else if (k == "--name")
      name = v;
    else if (k == "--role")
      role = v;
    else if (k == "--wheel-strength")
      wheel_strength = std::stoi(v);
    else if (k == "--wheel-reliable")
      wheel_reliable = v != "0";
    else if (k == "--write")
      write = v != "0";
    else {
      std::fprintf(stderr, "rogue: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  const bus::Vendor vendor = bus::parse_vendor(dds);
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  bus::ParticipantConfig cfg{vendor, domain, name};
  cfg.role = role;
  if (!keystore.empty()) {
    cfg.security = bus::security_files(keystore, enclave, vendor);
    if (!forge_from.empty()) {
      const auto theirs = bus::security_files(forge_from, enclave, vendor);
      cfg.security->permissions_ca = theirs.permissions_ca;
      cfg.security->governance = theirs.governance;
      cfg.security->permissions = theirs.permissions;
    }
  }
  std::string refused;
  const auto attempt = [&refused](auto make) {
    try {
      make();
    } catch (const std::exception& e) {
      refused += std::string(refused.empty() ? "" : "; ") + e.what();
    }
  };
  std::unique_ptr<bus::Participant> part;
  attempt([&] { part = bus::make_participant(cfg, qos); });
  std::optional<bus::Writer<mission::Goal>> goal_w;
  std::optional<bus::Writer<agents::AgentCommand>> cmd_w;
  std::optional<bus::Writer<mission::FaultInjection>> inject_w;
  std::optional<bus::Writer<control::WheelCommand>> wheel_w;
  std::unique_ptr<bus::Reader<estimation::StateEstimate>> est_r;
  if (part) {
    attempt([&] { goal_w.emplace(*part, std::string(topics::kGoal.name)); });
    attempt([&] { cmd_w.emplace(*part, std::string(topics::kAgentCommand.name)); });
    attempt([&] { inject_w.emplace(*part, std::string(topics::kFaultInjection.name)); });
    attempt([&] {
      const std::string t(topics::kWheelCommand.name);
      bus::QosProfile q = qos->profile_for_topic(t);
      if (wheel_reliable) q.reliability = bus::Reliability::kReliable;
      if (wheel_strength >= 0) q.ownership_strength = wheel_strength;
      wheel_w.emplace(*part, t, q);
    });
    attempt([&] {
      const std::string t(topics::kEstimate.name);
      est_r = std::make_unique<bus::Reader<estimation::StateEstimate>>(
          *part, t, bus::tool_qos(*qos, t, bus::Reliability::kBestEffort, bus::Durability::kVolatile));
    });
  }
  int matched = 0;
  long read = 0, written = 0;
  std::uint64_t seq = 1ULL << 30;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(max_seconds);
  auto next_orders = std::chrono::steady_clock::now();
  for (int i = 0; std::chrono::steady_clock::now() < end;) {
    if (!stop.empty() && std::filesystem::exists(stop)) break;
    estimation::StateEstimate e;
    while (est_r && est_r->take(e)) {
      ++read;
      for (std::uint8_t w = 1; write && w <= 4; ++w) {
        control::WheelCommand wc;
        wc.wheel(w);
        wc.stamp(e.stamp());  // the step the controllers are computing now
        wc.torque(1.0);
        wc.agent_id("control." + std::to_string(w));
        if (wheel_w && wheel_w->write(wc)) ++written;
      }
    }
    if (std::chrono::steady_clock::now() < next_orders) {
      std::this_thread::sleep_for(1ms);
      continue;
    }
    next_orders += 100ms;
    ++i;
    if (write) {
      mission::Goal g;
      g.id(900000 + static_cast<std::uint32_t>(i));
      g.x(9.0e4);
      g.y(-9.0e4);
      g.tolerance(1.0);
      if (goal_w && goal_w->write(g)) ++written;
      agents::AgentCommand c;
      c.seq(++seq);
      c.issuer("planner");
      c.target("*");
      c.target_role(common::Role::ROLE_CONTROL);
      c.kind(agents::CommandKind::CMD_SHUTDOWN);
      c.reason("forged");
      if (cmd_w && cmd_w->write(c)) ++written;
      mission::FaultInjection f;
      f.id(700000 + static_cast<std::uint32_t>(i));
      f.kind(mission::FaultKind::FAULT_MOTOR_OFF);
      f.target(mission::FaultTarget::TARGET_ALL_MOTORS);
      if (inject_w && inject_w->write(f)) ++written;
    }
    if (goal_w) matched = std::max(matched, goal_w->matched_count());
    if (cmd_w) matched = std::max(matched, cmd_w->matched_count());
    if (inject_w) matched = std::max(matched, inject_w->matched_count());
    if (wheel_w) matched = std::max(matched, wheel_w->matched_count());
    if (est_r) matched = std::max(matched, est_r->matched_count());
  }
  for (char& ch : refused) {
    if (ch == '"' || ch == '\n') ch = '\'';
  }
  std::printf("rogue matched %d read %ld written %ld refused \"%s\"\n", matched, read, written, refused.c_str());
  std::fflush(stdout);
  return 0;
}
