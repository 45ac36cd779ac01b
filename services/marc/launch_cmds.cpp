// marc launch SYSTEM.yaml: the supervisor (services/launch).
#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>

#include "cli.hpp"
#include "marc/launch/supervisor.hpp"

namespace marc::cli {
namespace {

std::string self_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  return std::filesystem::path(std::string(buf, static_cast<std::size_t>(n))).parent_path().string();
}

struct LaunchArgs {
  std::string system;
  std::string host = "local";
  std::string log_dir;
  std::optional<std::string> dds;
  std::optional<int> domain;
  bool no_mission = false, dry_run = false, list = false;
};

int cmd_launch(const LaunchArgs& a) {
  if (a.list || a.system.empty()) {
    for (const auto& s : launch::shipped_systems()) std::printf("%s\n", s.c_str());
    return a.list ? 0 : 2;
  }
  auto spec = launch::load_system(launch::resolve_system(a.system));
  launch::SupervisorOptions o;
  o.bin_dir = self_dir();
  o.host = a.host;
  o.dds = a.dds;
  if (a.dds) (void)bus::parse_vendor(*a.dds);
  o.domain = a.domain;
  o.run_mission = !a.no_mission;
  o.log_dir = a.log_dir.empty() ? (std::filesystem::temp_directory_path() /
                                   ("marc-" + spec.name + "-" + std::to_string(::getpid()))).string()
                                : a.log_dir;
  launch::Supervisor sup(std::move(spec), o);
  if (a.dry_run) {
    for (const auto& c : sup.children()) {
      std::string line;
      for (const auto& s : sup.command_of(c)) line += s + " ";
      std::printf("%s\n", line.c_str());
    }
    return 0;
  }
  return sup.run();
}

}  // namespace

void add_launch_commands(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<LaunchArgs>();
  auto* l = app.add_subcommand("launch", "start a system (SYSTEM.yaml or a shipped name), supervise it, run its mission");
  l->add_option("SYSTEM", a->system, "file or shipped system name (--list shows them)");
  l->add_option("--host", a->host, "start this host's share of the system")->capture_default_str();
  l->add_option("--log-dir", a->log_dir, "one log per process (default: a new temp directory)");
  l->add_option("--dds", a->dds, "every process on this vendor (overrides the file)");
  l->add_option("--domain", a->domain, "DDS domain id (overrides the file)")->check(CLI::Range(0, 232));
  l->add_flag("--no-mission", a->no_mission, "do not send the goal; run until signalled");
  l->add_flag("--dry-run", a->dry_run, "print the command of every process and exit");
  l->add_flag("--list", a->list, "list the shipped systems");
  l->callback([a, &exit_code] { exit_code = cmd_launch(*a); });
}

}  // namespace marc::cli
