// marc launch SYSTEM.yaml: the supervisor (services/launch).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "cli.hpp"
#include "marc/base/paths.hpp"
#include "marc/base/text_file.hpp"
#include "marc/launch/chaos.hpp"
#include "marc/launch/supervisor.hpp"
#include "marc/launch/systemd.hpp"
#include "marc/plant/faults.hpp"
#include "marc/plant/tracking.hpp"
#include "marc/service/mission.hpp"
#include "marc/train/delay_sweep_cli.hpp"
#include "marc/train/train.hpp"

namespace marc::cli {

// One run's outcome as a --json row (scenario, compare-delay, outcome).
nlohmann::json outcome_json(const service::Outcome& r) {
  return {{"reached", r.reached},
          {"refused_reached_claims", r.refused_claims},
          {"given_up", r.given_up},
          {"time_to_goal_s", r.reached ? nlohmann::json(r.time_to_goal) : nlohmann::json(nullptr)},
          {"final_error_m", r.final_error >= 0 ? nlohmann::json(r.final_error) : nlohmann::json(nullptr)},
          {"steps", r.steps},
          {"first_alarm_s", r.first_alarm_time >= 0 ? nlohmann::json(r.first_alarm_time) : nlohmann::json(nullptr)},
          {"alarm_networks", r.alarm_networks},
          {"actions", r.actions},
          {"shutdown", r.shutdown},
          {"shutdown_reason", r.shutdown_reason},
          {"tracking", r.tracking},
          {"rms_error_m", r.tracking && r.rms_error >= 0 ? nlohmann::json(r.rms_error) : nlohmann::json(nullptr)},
          {"max_error_m", r.tracking && r.max_error >= 0 ? nlohmann::json(r.max_error) : nlohmann::json(nullptr)},
          {"max_error_all_m",
           r.tracking && r.max_error_all >= 0 ? nlohmann::json(r.max_error_all) : nlohmann::json(nullptr)},
          {"track_samples", r.track_samples}};
}
namespace {

struct LaunchArgs {
  std::string system;
  std::string host = "local";
  std::string log_dir;
  std::optional<std::string> dds;
  std::optional<int> domain;
  std::string keystore;  // --keystore: DDS Security on, over the file's security: section
  bool no_mission = false, dry_run = false, list = false, show_args = false;
  std::string emit_systemd;      // DIR
  std::vector<std::string> set;  // NAME=VALUE
  std::string goal;              // X,Y: instead of the file's mission goal or track
};

int cmd_launch(const LaunchArgs& a) {
  if (a.list || a.system.empty()) {
    for (const auto& s : launch::shipped_systems()) std::printf("%s\n", s.c_str());
    return a.list ? 0 : 2;
  }
  auto spec = launch::load_system(launch::resolve_system(a.system));
  for (const auto& s : a.set) launch::set_argument(spec, s);
  if (!a.goal.empty()) launch::set_goal(spec, a.goal);
  if (!a.keystore.empty()) spec.keystore = std::filesystem::absolute(a.keystore).string();
  if (!spec.keystore.empty()) check_keystore(spec, a.dds);
  if (a.show_args) {
    std::printf("%s", launch::describe_arguments(spec).c_str());
    return 0;
  }
  launch::SupervisorOptions o;
  o.bin_dir = self_exe_dir();
  o.host = a.host;
  o.dds = a.dds;
  if (a.dds) (void)bus::parse_vendor(*a.dds);
  o.domain = a.domain;
  o.run_mission = !a.no_mission;
  o.log_dir =
      a.log_dir.empty()
          ? (std::filesystem::temp_directory_path() / ("marc-" + spec.name + "-" + std::to_string(::getpid()))).string()
          : a.log_dir;
  launch::Supervisor sup(std::move(spec), o);
  if (!a.emit_systemd.empty()) {
    const auto units = launch::systemd_units(sup, a.host, self_exe_dir() + "/marc");
    std::filesystem::create_directories(a.emit_systemd);
    for (const auto& [name, text] : units) {
      const auto path = std::filesystem::path(a.emit_systemd) / name;
      write_text(path.string(), text, "--emit-systemd");
      std::printf("%s\n", path.c_str());
    }
    const std::string target = "marc-" + sup.spec().name + ".target";
    std::printf(
        "%zu unit(s) for host %s; install them with: cp %s/marc-* /etc/systemd/system/ && systemctl "
        "daemon-reload && systemctl enable --now %s\n",
        units.size(), a.host.c_str(), a.emit_systemd.c_str(), target.c_str());
    return 0;
  }
  if (a.dry_run) {
    for (const auto& c : sup.children()) {
      // rt_priority as the shell would say it (the supervisor sets it between fork and exec).
      std::string line = c.spec.rt_priority ? "chrt -f " + std::to_string(c.spec.rt_priority) + " " : "";
      for (const auto& s : sup.command_of(c)) line += s + " ";
      std::printf("%s\n", line.c_str());
    }
    return 0;
  }
  return sup.run();
}

struct ScenarioArgs {
  std::string name;
  int seeds = 1;
  std::uint64_t first_seed = 1;
  std::string dds;
  std::string clock = "lockstep";
  std::string controller;
  int delay = 3;
  int domain = 60;
  std::string out;
  bool mixed = false;
  std::string delays = "3..10";        // compare-delay
  std::string json;                    // the rows, also as JSON to this file
  bool delays_given = false;           // --delays on the command line (track: a sweep)
  std::string track = "figure-eight";  // track: plant::parse_track
  std::string fault = "1";             // track: the plant's case (a thesis case or a named fault)
  std::string controllers = "rl,fbl";  // track: rl (the agents system), fbl (fbl-lockstep)
};

// What the thesis says a case ends in (SPEC §6), the outcome every seed is held to: the exit
// status of `marc scenario` is 1 when a seed missed it.
struct Expected {
  bool goal = true;       // reached, no shutdown; else a safe shutdown, goal not reached
  bool no_alarm = false;  // and no alarm at all (case 1: the fault vector is all 1)
  std::string text;
};

// "fl-gain-40, left-gain-60, ..." (plant::named_faults, without "nominal").
std::string named_fault_list() {
  std::string s;
  for (const auto& f : plant::named_faults()) {
    if (f.name != "nominal") s += (s.empty() ? "" : ", ") + f.name;
  }
  return s;
}

Expected expected_of(const std::string& c, int delay) {
  if (c == "1") return {true, true, "goal, no alarm"};
  // Issue 19's named faults: the rover can still be controlled, so the goal, with or without
  // a reconfiguration on the way (no thesis figure).
  if (plant::is_named_fault(c)) return {true, false, "goal (a named fault: controllable, no thesis figure)"};
  if (c == "3c") return {false, false, "safe shutdown"};
  if (c == "4" && delay >= 10) return {false, false, "safe shutdown (thesis: 10 T_s shuts down after 100 s)"};
  return {true, false, "goal"};
}

bool met(const service::Outcome& r, const Expected& e) {
  if (e.goal) return r.reached && !r.shutdown && (!e.no_alarm || r.first_alarm_time < 0);
  return r.shutdown && !r.reached;
}

// The thesis's figure for each case (SPEC §6), printed beside ours.
const char* thesis_figure(const std::string& c) {
  if (c == "1") return "arrives ~15 s, stops ~29 s; fault vector all 1 the whole run";
  if (c == "2") return "f_enc1 = 2 during ~5-6 s, R raised, vector back to 1, goal ~20 s";
  if (c == "3a") return "no detection needed (robust controller), goal reached";
  if (c.rfind("3b", 0) == 0) return "goal reached, slower, oscillating near the goal";
  if (c == "3c") return "f_unc = 2 at ~13 s, planner shuts down";
  if (c == "4") return "Td 3: fine; 5: degraded; 9: reaches goal after reconfiguration; 10: shutdown";
  if (plant::is_named_fault(c)) return "- (not a thesis case: a fault that needs a new controller, issue 19)";
  return "-";
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One quiet run of `spec` for a seed in its own (emptied) directory: the scenarios' unit.
service::Outcome run_seed(launch::SystemSpec spec, const ScenarioArgs& a, const std::filesystem::path& dir,
                          std::uint64_t seed) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ::setenv("MARC_SEED", std::to_string(seed).c_str(), 1);
  ::setenv("MARC_RUN_DIR", dir.c_str(), 1);
  launch::SupervisorOptions o;
  o.bin_dir = self_exe_dir();
  o.log_dir = (dir / "logs").string();
  if (!a.dds.empty()) o.dds = a.dds;
  o.domain = a.domain;
  o.quiet = true;
  launch::Supervisor sup(std::move(spec), o);
  sup.run();
  return sup.outcome();
}

// "3..10" or "3,5,9" -> the delays in periods.
std::vector<int> parse_delays(const std::string& s) {
  std::vector<int> out;
  std::smatch m;
  if (std::regex_match(s, m, std::regex(R"((\d+)\.\.(\d+))"))) {
    const int a = std::stoi(m[1].str()), b = std::stoi(m[2].str());
    for (int k = a; k <= b; ++k) out.push_back(k);
  } else {
    std::stringstream in(s);
    for (std::string t; std::getline(in, t, ',');) {
      if (!std::regex_match(t, std::regex(R"(\d+)"))) {
        out.clear();
        break;
      }
      out.push_back(std::stoi(t));
    }
  }
  if (out.empty() || out.size() > 64 ||
      std::any_of(out.begin(), out.end(), [](int k) { return k < 0 || k > plant::kMaxDelaySteps; })) {
    throw bus::ConfigError("scenario: --delays '" + s + "': use A..B or A,B,C with delays in 0.." +
                           std::to_string(plant::kMaxDelaySteps) + " periods");
  }
  return out;
}

// §6.4.3: the learned controller (Rl, every agent a process) against the model-based baseline
// (Fbl) under actuator delays of k T_s, one run per delay and seed each.
int cmd_compare_delay(const ScenarioArgs& a, const std::string& controller, const std::filesystem::path& run_dir) {
  const auto delays = parse_delays(a.delays);
  auto rl = launch::load_system(launch::resolve_system("agents"));
  auto fbl = launch::load_system(launch::resolve_system("fbl-lockstep"));
  rl.clock = fbl.clock = std::string(service::to_string(service::parse_clock(a.clock)));
  ::setenv("MARC_CASE", "4", 1);
  ::setenv("MARC_CONTROLLER", std::filesystem::absolute(controller).c_str(), 1);
  std::printf("compare-delay: case 4 (all motors delayed by k T_s from step 500), seeds %llu..%llu, clock %s\n",
              static_cast<unsigned long long>(a.first_seed),
              static_cast<unsigned long long>(a.first_seed + a.seeds - 1), rl.clock.c_str());
  std::printf("%-6s %-8s %-10s %-12s %-10s | %-8s %-10s %-12s\n", "delay", "Rl", "time", "error", "shutdown", "Fbl",
              "time", "error");
  auto run_one = [&](launch::SystemSpec spec, const std::filesystem::path& dir, std::uint64_t seed, int k,
                     bool is_fbl) {
    ::setenv("MARC_DELAY", std::to_string(k).c_str(), 1);
    if (is_fbl) {
      for (auto& p : spec.processes) {
        if (p.role == "plant") p.args = {"--case", "4", "--delay", std::to_string(k), "--seed", std::to_string(seed)};
      }
    }
    return run_seed(std::move(spec), a, dir, seed);
  };
  auto cell = [](const service::Outcome& r, char* t, char* e) {
    std::snprintf(t, 16, "-");
    std::snprintf(e, 16, "-");
    if (r.reached) std::snprintf(t, 16, "%.2f s", r.time_to_goal);
    if (r.final_error >= 0) std::snprintf(e, 16, "%.3f m", r.final_error);
  };
  nlohmann::json rows = nlohmann::json::array();
  int missed = 0;
  for (int k : delays) {
    int rl_ok = 0, fbl_ok = 0, shutdowns = 0;
    service::Outcome last_rl, last_fbl;
    const Expected rl_expected = expected_of("4", k);
    for (int i = 0; i < a.seeds && !service::StopSignal::requested(); ++i) {
      const auto seed = a.first_seed + static_cast<std::uint64_t>(i);
      last_rl = run_one(rl, run_dir / ("d" + std::to_string(k)) / ("rl-seed" + std::to_string(seed)), seed, k, false);
      last_fbl = run_one(fbl, run_dir / ("d" + std::to_string(k)) / ("fbl-seed" + std::to_string(seed)), seed, k, true);
      rl_ok += last_rl.reached ? 1 : 0;
      fbl_ok += last_fbl.reached ? 1 : 0;
      shutdowns += last_rl.shutdown ? 1 : 0;
      const bool rl_met = met(last_rl, rl_expected);
      missed += rl_met ? 0 : 1;
      auto rl_row = outcome_json(last_rl);
      rl_row.update(
          {{"delay_ts", k}, {"seed", seed}, {"controller", "rl"}, {"expected", rl_expected.text}, {"met", rl_met}});
      auto fbl_row = outcome_json(last_fbl);
      fbl_row.update({{"delay_ts", k}, {"seed", seed}, {"controller", "fbl"}, {"thesis", k >= 4 ? "fails" : "holds"}});
      rows.push_back(std::move(rl_row));
      rows.push_back(std::move(fbl_row));
      // A delay's row comes after all its seeds: this says where the sweep is meanwhile.
      std::fprintf(stderr,
                   "compare-delay: %d T_s, seed %d of %d: Rl reached %d, Fbl reached %d; Rl runs missed so far %d\n", k,
                   i + 1, a.seeds, rl_ok, fbl_ok, missed);
    }
    char rt[16], re[16], ft[16], fe[16];
    cell(last_rl, rt, re);
    cell(last_fbl, ft, fe);
    std::printf("%-6s %-8s %-10s %-12s %-10s | %-8s %-10s %-12s\n", (std::to_string(k) + " Ts").c_str(),
                (std::to_string(rl_ok) + "/" + std::to_string(a.seeds)).c_str(), rt, re,
                std::to_string(shutdowns).c_str(), (std::to_string(fbl_ok) + "/" + std::to_string(a.seeds)).c_str(), ft,
                fe);
    std::fflush(stdout);
  }
  std::printf("(time and error: the last seed's run; Rl/Fbl: runs that reached the goal)\n");
  std::printf("thesis (§6.4.3): Fbl fails from T_d = 4 T_s; Rl tolerates up to 9 T_s\nlogs: %s\n", run_dir.c_str());
  write_text(
      a.json,
      nlohmann::json{{"scenario", "compare-delay"}, {"rows", rows}, {"rl_runs_missing_the_thesis_outcome", missed}}
          .dump(2),
      "scenario --json");
  // Judged: Rl against the thesis's case 4 (goal up to 9 T_s, shutdown from 10); Fbl is reported.
  if (missed > 0) {
    std::printf("%d Rl run(s) missed the thesis's outcome (goal up to 9 T_s, safe shutdown from 10 T_s)\n", missed);
  }
  return missed > 0 ? 1 : 0;
}

// `marc scenario track` (issue 18 item 2-3 over DDS): the trajectory-tracking task with every
// agent a process. Rl = the shipped `agents` system (monitor, planner, four control agents: the
// whole agent system, which may reconfigure), Fbl = `fbl-lockstep` (the simple Fbl service), both
// fed by the navigator's --track law; Fbl-KP = `fbl-lockstep` whose Fbl runs K&P's cascade on the
// trajectory itself (marc-fbl --kp); the judge scores the ground truth (service::wait_for_track,
// plant::TrackingCriterion: RMS <= 1 m and max <= 2 m after 20 s). One fault (--fault, --delay) or,
// with --delays, a sweep of case 4's delay with the thresholds (first delay with fewer than half
// the seeds tracked, first with none). Judged (MISSED, exit 1): the nominal runs only — case 1, or
// delay 0 of a sweep — which must be tracked; a fault's runs are measured (no thesis figure says
// how well a faulty rover tracks).
// The track's arguments, checked before anything runs (or trains): the task, the systems.
plant::TrackTask track_task_of(const ScenarioArgs& a) {
  try {
    return plant::parse_track(a.track);
  } catch (const std::invalid_argument& e) {
    throw bus::ConfigError(std::string("scenario track: --track: ") + e.what());
  }
}

std::vector<std::string> track_controllers_of(const ScenarioArgs& a) {
  std::vector<std::string> kinds;
  std::stringstream in(a.controllers);
  for (std::string t; std::getline(in, t, ',');) {
    if (t != "rl" && t != "fbl" && t != "fbl-kp") {
      throw bus::ConfigError("scenario track: --controllers '" + a.controllers +
                             "': use a comma list of rl, fbl, fbl-kp (e.g. rl,fbl)");
    }
    if (std::find(kinds.begin(), kinds.end(), t) == kinds.end()) kinds.push_back(t);
  }
  if (kinds.empty()) throw bus::ConfigError("scenario track: --controllers is empty: use rl, fbl, fbl-kp or a list");
  if (!a.delays_given && a.fault != "4" && !plant::is_named_fault(a.fault)) {
    try {
      (void)plant::parse_thesis_case(a.fault);
    } catch (const std::invalid_argument& e) {
      throw bus::ConfigError(std::string("scenario track: --fault: ") + e.what() +
                             ", or a named fault: " + named_fault_list());
    }
  }
  if (a.delays_given) (void)parse_delays(a.delays);
  return kinds;
}

int cmd_track(const ScenarioArgs& a, const std::string& controller, const std::filesystem::path& run_dir) {
  const plant::TrackTask task = track_task_of(a);
  const std::vector<std::string> kinds = track_controllers_of(a);
  const std::vector<int> delays = a.delays_given ? parse_delays(a.delays) : std::vector<int>{a.delay};
  const std::string plant_case = a.delays_given ? "4" : a.fault;
  std::map<std::string, launch::SystemSpec> systems;
  for (const auto& k : kinds) {
    auto spec = launch::load_system(launch::resolve_system(k == "rl" ? "agents" : "fbl-lockstep"));
    spec.clock = std::string(service::to_string(service::parse_clock(a.clock)));
    spec.mission.goal.reset();
    spec.mission.track = task;
    // Lockstep runs as fast as the processes go; a realtime track needs its duration and a margin.
    spec.mission.timeout =
        std::max(spec.mission.timeout, launch::Millis(static_cast<long>(task.duration * 3000) + 60000));
    systems.emplace(k, std::move(spec));
  }
  ::setenv("MARC_CONTROLLER", std::filesystem::absolute(controller).c_str(), 1);
  std::printf("scenario track %s: plant case %s%s, %d seed(s) from %llu, clock %s, controllers %s\n",
              plant::to_string(task).c_str(), plant_case.c_str(),
              a.delays_given      ? (", delays " + a.delays + " T_s").c_str()
              : plant_case == "4" ? (", delay " + std::to_string(a.delay) + " T_s").c_str()
                                  : "",
              a.seeds, static_cast<unsigned long long>(a.first_seed), systems.begin()->second.clock.c_str(),
              a.controllers.c_str());
  std::printf(
      "criterion: COM error to the trajectory (ground truth), RMS <= %.1f m and max <= %.1f m over t >= %.0f s\n",
      plant::TrackingCriterion{}.max_rms, plant::TrackingCriterion{}.max_error, plant::TrackingCriterion{}.settle_time);
  std::printf("%-6s %-6s %-4s %s\n", "delay", "ctrl", "seed", service::scenario_header(true).c_str());
  std::fflush(stdout);
  nlohmann::json rows = nlohmann::json::array(), summary = nlohmann::json::array();
  struct Threshold {
    int below_half = -1, none = -1;
  };
  std::map<std::string, Threshold> thresholds;
  int missed = 0;
  std::vector<std::string> lines;
  for (int k : delays) {
    const std::string delay_label = a.delays_given || plant_case == "4" ? std::to_string(k) + " Ts" : "-";
    for (const auto& kind : kinds) {
      int passed = 0, alarms = 0, shutdowns = 0;
      std::vector<double> rms, mx;
      const auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < a.seeds && !service::StopSignal::requested(); ++i) {
        const auto seed = a.first_seed + static_cast<std::uint64_t>(i);
        auto spec = systems.at(kind);
        for (auto& p : spec.processes) {
          if (p.role == "plant") {
            p.args = {"--case", plant_case, "--delay", std::to_string(k), "--seed", std::to_string(seed)};
          }
          if (p.role == "fbl" && kind == "fbl-kp") p.args.insert(p.args.end(), {"--kp", plant::to_string(task)});
        }
        const auto dir = run_dir / ("d" + std::to_string(k)) / (kind + "-seed" + std::to_string(seed));
        const auto r = run_seed(std::move(spec), a, dir, seed);
        passed += r.reached ? 1 : 0;
        alarms += r.first_alarm_time >= 0 ? 1 : 0;
        shutdowns += r.shutdown ? 1 : 0;
        rms.push_back(r.rms_error >= 0 ? r.rms_error : std::numeric_limits<double>::infinity());
        mx.push_back(r.max_error >= 0 ? r.max_error : std::numeric_limits<double>::infinity());
        const bool judged = a.delays_given ? k == 0 : plant_case == "1";  // the nominal rover must be tracked
        if (judged && !r.reached) ++missed;
        std::printf("%-6s %-6s %-4llu %s%s\n", delay_label.c_str(), kind.c_str(), static_cast<unsigned long long>(seed),
                    service::scenario_row(r).c_str(), judged && !r.reached ? "  MISSED" : "");
        std::fflush(stdout);
        auto row = outcome_json(r);
        const nlohmann::json delay_json = delay_label == "-" ? nlohmann::json(nullptr) : nlohmann::json(k);
        row.update({{"delay_ts", delay_json}, {"seed", seed}, {"controller", kind}, {"plant_case", plant_case}});
        rows.push_back(std::move(row));
      }
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      auto& th = thresholds[kind];
      if (th.below_half < 0 && 2 * passed < a.seeds) th.below_half = k;
      if (th.none < 0 && passed == 0) th.none = k;
      char b[256];
      std::snprintf(b, sizeof b,
                    "%-6s %-6s %2d/%-3d rms median %.3f m  max median %.3f m  alarms %d  shutdowns %d  %.1f s/seed",
                    delay_label.c_str(), kind.c_str(), passed, a.seeds, median(rms), median(mx), alarms, shutdowns,
                    wall / std::max(1, a.seeds));
      lines.emplace_back(b);
      std::fprintf(stderr, "scenario track: %s\n", b);
      summary.push_back({{"delay_ts", delay_label == "-" ? nlohmann::json(nullptr) : nlohmann::json(k)},
                         {"controller", kind},
                         {"seeds", a.seeds},
                         {"tracked", passed},
                         {"median_rms_m", median(rms)},
                         {"median_max_m", median(mx)},
                         {"alarms", alarms},
                         {"shutdowns", shutdowns},
                         {"wall_s_per_seed", wall / std::max(1, a.seeds)}});
    }
    if (service::StopSignal::requested()) break;
  }
  std::printf("summary (tracked / seeds, medians over every seed):\n");
  for (const auto& l : lines) std::printf("  %s\n", l.c_str());
  nlohmann::json th_json = nlohmann::json::array();
  if (a.delays_given) {
    for (const auto& [kind, th] : thresholds) {
      std::printf("  %s: fewer than half tracked from %s, none from %s (thesis: %s fails from %d T_s)\n", kind.c_str(),
                  th.below_half < 0 ? "no delay swept" : (std::to_string(th.below_half) + " T_s").c_str(),
                  th.none < 0 ? "no delay swept" : (std::to_string(th.none) + " T_s").c_str(),
                  kind == "rl" ? "Rl" : "Fbl", kind == "rl" ? 10 : 4);
      th_json.push_back(
          {{"controller", kind},
           {"first_below_half_ts", th.below_half < 0 ? nlohmann::json(nullptr) : nlohmann::json(th.below_half)},
           {"first_none_ts", th.none < 0 ? nlohmann::json(nullptr) : nlohmann::json(th.none)},
           {"thesis_fails_from_ts", kind == "rl" ? 10 : 4}});
    }
  }
  std::printf("%s\nlogs: %s\n",
              missed > 0 ? (std::to_string(missed) + " judged run(s) not tracked").c_str()
                         : "every judged run tracked (judged: the nominal runs, case 1 or delay 0 of a sweep)",
              run_dir.c_str());
  write_text(a.json,
             nlohmann::json{{"scenario", "track"},
                            {"track", plant::to_string(task)},
                            {"plant_case", plant_case},
                            {"clock", systems.begin()->second.clock},
                            {"criterion",
                             {{"settle_time_s", plant::TrackingCriterion{}.settle_time},
                              {"max_rms_m", plant::TrackingCriterion{}.max_rms},
                              {"max_error_m", plant::TrackingCriterion{}.max_error}}},
                            {"rows", rows},
                            {"summary", summary},
                            {"thresholds", th_json},
                            {"missed", missed}}
                 .dump(2),
             "scenario --json");
  return missed > 0 ? 1 : 0;
}

int cmd_scenario(const ScenarioArgs& a) {
  const bool compare = a.name == "compare-delay";
  const bool track = a.name == "track";
  try {
    if (!compare && !track && !plant::is_named_fault(a.name)) (void)plant::parse_thesis_case(a.name);
    if (track) {
      (void)track_task_of(a);
      (void)track_controllers_of(a);
    }
  } catch (const std::invalid_argument& e) {
    throw bus::ConfigError(std::string("scenario: ") + e.what() +
                           ", compare-delay, track, or a named fault: " + named_fault_list());
  }
  const auto run_dir = std::filesystem::path(
      a.out.empty()
          ? (std::filesystem::temp_directory_path() / ("marc-scenario-" + a.name + "-" + std::to_string(::getpid())))
                .string()
          : a.out);
  std::filesystem::create_directories(run_dir);
  std::string controller = a.controller;
  if (controller.empty()) {
    std::printf("scenario %s: no --controller: training one in-process (marc train --seed 3)\n", a.name.c_str());
    std::fflush(stdout);
    train::TrainOptions t;
    t.seed = 3;
    t.out_dir = run_dir / "train";
    t.evaluate_case1 = false;
    t.write_png = false;
    const auto r = train::train(t);
    if (!r.converged) throw std::runtime_error("scenario: training did not converge; pass --controller FILE");
    controller = r.controller_file.string();
    std::printf("trained in %.1f s (%d episodes): %s\n", r.wall_s, r.learning_episodes, controller.c_str());
  }
  if (compare) return cmd_compare_delay(a, controller, run_dir);
  if (track) return cmd_track(a, controller, run_dir);
  auto spec = launch::load_system(launch::resolve_system(a.mixed ? "agents-mixed" : "agents"));
  spec.clock = std::string(service::to_string(service::parse_clock(a.clock)));
  ::setenv("MARC_CASE", a.name.c_str(), 1);
  ::setenv("MARC_DELAY", std::to_string(a.delay).c_str(), 1);
  ::setenv("MARC_CONTROLLER", std::filesystem::absolute(controller).c_str(), 1);
  std::printf("scenario case %s%s: %d seed(s), clock %s, %s\n", a.name.c_str(),
              a.name == "4" ? (" (delay " + std::to_string(a.delay) + " Ts)").c_str() : "", a.seeds, spec.clock.c_str(),
              a.mixed ? "vendors mixed" : (a.dds.empty() ? spec.dds.c_str() : a.dds.c_str()));
  std::printf("%-5s %s\n", "seed", service::scenario_header().c_str());
  std::fflush(stdout);
  std::vector<double> t_goal, err, t_detect;
  int reached = 0, shutdowns = 0, detected = 0, missed = 0;
  const Expected expected = expected_of(a.name, a.delay);
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < a.seeds; ++i) {
    const auto seed = a.first_seed + static_cast<std::uint64_t>(i);
    const auto r = run_seed(spec, a, run_dir / ("seed" + std::to_string(seed)), seed);
    const bool ok = met(r, expected);
    missed += ok ? 0 : 1;
    std::printf("%-5llu %s%s\n", static_cast<unsigned long long>(seed), service::scenario_row(r).c_str(),
                ok ? "" : "  MISSED");
    std::fflush(stdout);
    auto row = outcome_json(r);
    row.update({{"seed", seed}, {"met", ok}});
    rows.push_back(std::move(row));
    if (r.reached) {
      ++reached;
      t_goal.push_back(r.time_to_goal);
    }
    if (r.final_error >= 0) err.push_back(r.final_error);
    if (r.first_alarm_time >= 0) {
      ++detected;
      t_detect.push_back(r.first_alarm_time);
    }
    if (r.shutdown) ++shutdowns;
    // The running summary on stderr (the table on stdout stays one row per seed).
    std::fprintf(stderr, "scenario %s: %d of %d seed(s) done: reached %d, shutdowns %d, missed %d\n", a.name.c_str(),
                 i + 1, a.seeds, reached, shutdowns, missed);
    if (service::StopSignal::requested()) break;
  }
  std::printf(
      "summary: reached %d/%d, time to goal median %.2f s, final error median %.3f m, "
      "alarms %d (first at median %.2f s), shutdowns %d\n",
      reached, a.seeds, median(t_goal), median(err), detected, median(t_detect), shutdowns);
  std::printf("thesis (one run): %s\nexpected of every seed: %s; missed by %d of %d\nlogs: %s\n", thesis_figure(a.name),
              expected.text.c_str(), missed, static_cast<int>(rows.size()), run_dir.c_str());
  write_text(a.json,
             nlohmann::json{{"scenario", a.name},
                            {"delay_ts", a.name == "4" ? nlohmann::json(a.delay) : nlohmann::json(nullptr)},
                            {"clock", spec.clock},
                            {"expected", expected.text},
                            {"rows", rows},
                            {"missed", missed},
                            {"reached", reached},
                            {"shutdowns", shutdowns}}
                 .dump(2),
             "scenario --json");
  return missed > 0 ? 1 : 0;
}

struct ChaosArgs {
  std::string system;
  std::uint64_t seed = 1;
  double duration_s = 20, warmup_s = 3;
  int kills = 4;
  std::vector<std::string> only;
  std::vector<std::string> net;
  std::optional<std::string> dds;
  std::optional<int> domain;
  std::string log_dir, report;
  std::string keystore;  // --keystore: DDS Security on
  bool allow_shutdown = false;
  bool plan_only = false;
  std::vector<std::string> set;  // NAME=VALUE
  std::string goal;              // X,Y (as marc launch --goal)
};

int cmd_chaos(const ChaosArgs& a) {
  auto spec = launch::load_system(launch::resolve_system(a.system));
  for (const auto& s : a.set) launch::set_argument(spec, s);
  if (!a.goal.empty()) launch::set_goal(spec, a.goal);
  if (!a.keystore.empty()) spec.keystore = std::filesystem::absolute(a.keystore).string();
  if (!spec.keystore.empty() && !a.plan_only) check_keystore(spec, a.dds);
  launch::ChaosOptions o;
  o.seed = a.seed;
  o.duration = std::chrono::milliseconds(static_cast<long>(a.duration_s * 1000));
  o.warmup = std::chrono::milliseconds(static_cast<long>(a.warmup_s * 1000));
  o.kills = a.kills;
  o.only = a.only;
  o.allow_shutdown = a.allow_shutdown;
  for (const auto& n : a.net) o.net.push_back(launch::parse_net_fault(n));
  o.supervisor.bin_dir = self_exe_dir();
  o.supervisor.dds = a.dds;
  if (a.dds) (void)bus::parse_vendor(*a.dds);
  o.supervisor.domain = a.domain;
  o.supervisor.log_dir =
      a.log_dir.empty()
          ? (std::filesystem::temp_directory_path() / ("marc-chaos-" + spec.name + "-" + std::to_string(::getpid())))
                .string()
          : a.log_dir;
  if (a.plan_only) {  // the seed's schedule; nothing is started
    const auto plan = launch::make_plan(spec, o);
    std::printf("%s", plan.text().c_str());
    write_text(a.report, plan.to_json(), "chaos --report");
    return 0;
  }
  const auto rep = launch::run_chaos(std::move(spec), o);
  std::printf("%s", rep.text().c_str());
  write_text(a.report, rep.to_json(), "chaos --report");
  std::printf("logs: %s\n", o.supervisor.log_dir.c_str());
  return rep.ok() ? 0 : 1;
}

}  // namespace

void add_launch_commands(CLI::App& app, int& exit_code) {
  auto ca = std::make_shared<ChaosArgs>();
  auto* ch =
      app.add_subcommand("chaos",
                         "run a system's mission under a seeded nemesis (kill -9 of its agents, network loss, delay, "
                         "partitions) and check "
                         "the invariants: goal or safe shutdown, every agent back, M_s intact, no shm left");
  ch->add_option("SYSTEM", ca->system, "file or shipped system name")->required();
  ch->add_option("--seed", ca->seed, "seed of the nemesis (which process, when)")->capture_default_str();
  ch->add_option("--duration", ca->duration_s, "kills are spread over [warm-up, duration] seconds of the mission")
      ->check(CLI::Range(0.5, 86400.0))
      ->capture_default_str();
  ch->add_option("--warmup", ca->warmup_s, "no kill before this [s]")
      ->check(CLI::Range(0.0, 86400.0))
      ->capture_default_str();
  ch->add_option("--kills", ca->kills, "number of kills")->check(CLI::Range(0, 100000))->capture_default_str();
  ch->add_option("--only", ca->only, "kill only these processes (names in the file)")->delimiter(',');
  ch->add_option("--dds", ca->dds, "every process on this vendor (overrides the file)");
  ch->add_option("--domain", ca->domain, "DDS domain id (overrides the file)")->check(CLI::Range(0, 232));
  ch->add_option("--log-dir", ca->log_dir, "one log per process (default: a new temp directory)");
  ch->add_option("--keystore", ca->keystore,
                 "DDS Security on: every process, the mission and the chaos observer with their identities in this "
                 "keystore (as marc launch --keystore)");
  ch->add_option("--report", ca->report, "also write the report as JSON to this file");
  ch->add_option("--net", ca->net,
                 "network fault, repeatable: 'loss P%', 'delay Dms', 'partition HOST Ts' (the hosts become network "
                 "namespaces on a hub that applies them; a one-host system: one per process; needs root)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  ch->add_option("--set", ca->set, "NAME=VALUE, repeatable: the value of the system's ${NAME} (as marc launch --set)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  ch->add_option("--goal", ca->goal, "X,Y: the mission drives to this goal [m] (as marc launch --goal)");
  ch->add_flag("--allow-shutdown", ca->allow_shutdown,
               "a safe shutdown is a correct end (a case with an unlearnable fault)");
  ch->add_flag(
      "--plan-only", ca->plan_only,
      "print the seed's schedule (kills, network faults) and exit without starting anything; --report: as JSON");
  ch->callback([ca, &exit_code] { exit_code = cmd_chaos(*ca); });

  auto sa = std::make_shared<ScenarioArgs>();
  auto* sc = app.add_subcommand(
      "scenario", "run a thesis case with every agent a process, over seeds: outcome table beside the thesis's figure");
  sc->add_option("CASE", sa->name,
                 "1 2 3a 3b-flfr 3b-flrr 3c 4, compare-delay (Rl vs Fbl, §6.4.3), track (the trajectory-tracking "
                 "task, Rl and Fbl), or a named fault of issue 19 (left-gain-40, fl-stuck, delay-40, ...: "
                 "marc_fault_sweep --list)")
      ->required();
  auto* delays_opt = sc->add_option("--delays", sa->delays,
                                    "compare-delay: delays in periods, A..B or A,B,C; track: sweep case 4's delay "
                                    "over these")
                         ->capture_default_str();
  sc->add_option("--track", sa->track,
                 "track: figure-eight|circle[,size=M][,period=S][,duration=S] (defaults 5 m, 40 s, 60 s)")
      ->capture_default_str();
  sc->add_option("--fault", sa->fault, "track: the plant's case without --delays (a thesis case or a named fault)")
      ->capture_default_str();
  sc->add_option("--controllers", sa->controllers,
                 "track: a comma list of rl (the agents system), fbl (fbl-lockstep), fbl-kp (fbl-lockstep with "
                 "Kozlowski & Pazderski's cascade)")
      ->capture_default_str();
  sc->add_option("--seeds", sa->seeds, "number of seeds")->check(CLI::Range(1, 1000))->capture_default_str();
  sc->add_option("--first-seed", sa->first_seed, "first seed")->capture_default_str();
  sc->add_option("--dds", sa->dds, "every process on this vendor (default: the system file's)");
  sc->add_flag("--mixed", sa->mixed, "vendors mixed across the processes (agents-mixed)");
  sc->add_option("--clock", sa->clock, "lockstep | realtime")->capture_default_str();
  sc->add_option("--controller", sa->controller, "controller file of `marc train` (default: train one)");
  sc->add_option("--delay", sa->delay, "case 4: actuator delay in periods")
      ->check(CLI::Range(0, 63))
      ->capture_default_str();
  sc->add_option("--domain", sa->domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  sc->add_option("--out", sa->out, "run directory (logs, planner memories per seed)");
  sc->add_option("--json", sa->json,
                 "also write every seed's row (and whether it met the case's expected outcome) to this file");
  sc->footer(
      "Exit status: 0 when every seed met the case's expected outcome (the thesis's: the goal in 1, 2, 3a, "
      "3b, 4 up to 9 T_s, without an alarm in 1; a safe shutdown in 3c and 4 from 10 T_s; compare-delay "
      "judges Rl by case 4's; track judges its nominal runs: tracked within RMS 1 m and max 2 m after 20 s), 1 "
      "when a seed missed it, 2 on a configuration error.");
  sc->callback([sa, delays_opt, &exit_code] {
    sa->delays_given = delays_opt->count() > 0;
    exit_code = cmd_scenario(*sa);
  });

  auto* sw = app.add_subcommand("sweep",
                                "delay sweeps to failure over seeds, in-process (no DDS): the tracking and goal "
                                "tasks with Fbl-KP, Fbl-simple and Rl-default (docs/thesis-results.md)");
  train::configure_delay_sweep(*sw);

  auto a = std::make_shared<LaunchArgs>();
  auto* l =
      app.add_subcommand("launch", "start a system (SYSTEM.yaml or a shipped name), supervise it, run its mission");
  l->footer(
      "Every process gets MARC_LAUNCH_ID, the same across its restarts (a restarted planner resumes its "
      "stored mode only within one launch); set it in the environment to make the supervisors of several "
      "hosts one launch.");
  l->add_option("SYSTEM", a->system, "file or shipped system name (--list shows them)");
  l->add_option("--host", a->host, "start this host's share of the system")->capture_default_str();
  l->add_option("--log-dir", a->log_dir, "one log per process (default: a new temp directory)");
  l->add_option("--dds", a->dds, "every process on this vendor (overrides the file)");
  l->add_option("--domain", a->domain, "DDS domain id (overrides the file)")->check(CLI::Range(0, 232));
  l->add_option("--keystore", a->keystore,
                "DDS Security on: every process, and the mission, with its identity in this keystore "
                "(`marc security create DIR SYSTEM`; overrides the file's security:)");
  l->add_flag("--no-mission", a->no_mission, "do not send the goal; run until signalled");
  l->add_flag("--dry-run", a->dry_run, "print the command of every process and exit");
  l->add_option("--emit-systemd", a->emit_systemd,
                "write this host's processes as systemd units (and a target, and the mission's goal) into DIR and "
                "exit: the host boots into its share of the system without a supervisor (docs/deployment.md)");
  l->add_flag("--list", a->list, "list the shipped systems");
  l->add_option("--set", a->set,
                "NAME=VALUE, repeatable: the value of the system's ${NAME} (before the environment "
                "variable NAME and the default under args:)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  l->add_option("--goal", a->goal,
                "X,Y: the mission drives to this goal [m] instead of the file's goal or track (timeout and "
                "tolerance stay the file's)");
  l->add_flag("--show-args", a->show_args,
              "list the system's arguments: each one's value and where it comes from, its help");
  l->callback([a, &exit_code] { exit_code = cmd_launch(*a); });
}

}  // namespace marc::cli
