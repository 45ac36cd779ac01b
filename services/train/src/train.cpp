#include "marc/train/train.hpp"

#include "marc/base/utc.hpp"
#include "marc/brains/online_learning.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string_view>

extern char** environ;

namespace marc::train {

namespace fs = std::filesystem;

// Measured on the plant and explained in docs/brains.md, "marc train".
brains::TrainerParams default_trainer_params() {
  brains::TrainerParams p;
  p.horizon = 4000;              // 40 s learning episodes (§6.4.1)
  p.test_horizon = 3000;         // the navigator needs 20 s + settling to reach a 50 m goal
  p.terminate_on_reach = false;  // eps -> 0: early ends skip the steady state
  p.v_ref_max = 3.0;             // Table 6.3, redrawn while infeasible
  p.omega_ref_max = std::numbers::pi;
  p.zero_reference_probability = 0.2;
  p.average_episodes = 100;
  p.xi_v = 0.04;      // 2 x Fbl's test MSE(v) on the same test distribution
  p.xi_omega = 0.16;  // 2 x Fbl's test MSE(omega)
  p.max_episodes = 4000;
  p.test_every = 20;
  p.test_episodes = 3;
  return p;
}

brains::LearnerParams default_learner_params() { return brains::trained_learner_params(); }

namespace {

std::string format(const char* fmt, auto... args) {
  std::array<char, 1024> buf{};  // (the longest use, the provenance notes, is ~300)
  (void)std::snprintf(buf.data(), buf.size(), fmt, args...);
  return buf.data();
}

// gnuplot single-quoted string: '' is a literal quote.
std::string gp_quote(const fs::path& p) {
  std::string s = "'";
  for (char c : p.string()) {
    s += c;
    if (c == '\'') s += '\'';
  }
  return s + "'";
}

void check_options(const TrainOptions& o) {
  if (o.max_episodes < 0) throw std::invalid_argument("train: max_episodes must be >= 0");
  if (o.xi_v < 0.0 || o.xi_omega < 0.0) {
    throw std::invalid_argument("train: xi_v and xi_omega must be >= 0 (0: default)");
  }
  if (o.trainer.test_every < 1 || o.trainer.test_episodes < 1 || o.trainer.horizon < 1 || o.trainer.test_horizon < 1) {
    throw std::invalid_argument("train: trainer horizon, test_horizon, test_every and test_episodes must be >= 1");
  }
}

}  // namespace

fs::path find_program(const std::string& name) {
  if (name.empty()) return {};
  if (name.find('/') != std::string::npos) {
    return ::access(name.c_str(), X_OK) == 0 ? fs::path(name) : fs::path();
  }
  const char* path = std::getenv("PATH");
  std::string_view rest = path != nullptr ? path : "/usr/bin:/bin";
  while (!rest.empty()) {
    const std::size_t colon = rest.find(':');
    const std::string_view dir = rest.substr(0, colon);
    rest = colon == std::string_view::npos ? std::string_view() : rest.substr(colon + 1);
    if (dir.empty()) continue;
    fs::path candidate = fs::path(dir) / name;
    if (::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

void write_curve_csv(std::span<const brains::EpisodeRecord> curve, const fs::path& file) {
  std::ofstream f(file, std::ios::trunc);
  if (!f) throw std::runtime_error("train: cannot write the learning curve '" + file.string() + "'");
  f << "episode,test,steps,mse_v,mse_omega,v_ref,omega_ref\n";
  for (const brains::EpisodeRecord& r : curve) {
    f << format("%d,%d,%d,%.17g,%.17g,", r.index, r.test ? 1 : 0, r.steps, r.mse_v, r.mse_omega);
    if (!r.test)
      f << format("%.17g,%.17g", r.v_ref, r.omega_ref);
    else
      f << ",";
    f << '\n';
  }
  f.flush();
  if (!f) throw std::runtime_error("train: cannot write the learning curve '" + file.string() + "'");
}

PlotStatus run_gnuplot(const fs::path& exe, const fs::path& script, const fs::path& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::string arg0 = exe.string();
  std::string arg1 = script.string();
  std::array<char*, 3> argv{arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return {false, "cannot start " + exe.string() + ": " + std::strerror(rc)};
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return {false, "waitpid for gnuplot failed"};
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    return {false, "gnuplot failed on " + script.string() + " (exit status " +
                       std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "); its output is in " +
                       log.string()};
  }
  return {};
}

PlotStatus plot_curve(const fs::path& csv, const fs::path& png, const std::string& gnuplot, double xi_v,
                      double xi_omega) {
  const fs::path exe = find_program(gnuplot);
  if (exe.empty()) {
    return {false, "gnuplot ('" + gnuplot +
                       "') not found: install the Debian package gnuplot-nox (apt-get install "
                       "gnuplot-nox) to get " +
                       png.string() +
                       "; the CSV and the controller "
                       "were written"};
  }
  fs::path script = png;
  script.replace_extension(".gp");
  fs::path log = png;
  log.replace_extension(".gnuplot.log");
  {
    std::ofstream s(script, std::ios::trunc);
    s << "# marc train: learning curves (thesis figs 6.7 / 6.8). Regenerate: gnuplot " << script.filename().string()
      << "\n"
      << "set terminal png size 1000,800\n"
      << "set output " << gp_quote(png) << "\n"
      << "set datafile separator ','\n"
      << "set datafile missing ''\n"
      << "set logscale y\n"
      << "set grid\n"
      << "set key top right\n"
      << "set multiplot layout 2,1 title 'marc train: MSE per episode "
         "(controller tests: mean of the test goals, through the kinematic loop)'\n"
      << "set ylabel 'MSE(v) [(m/s)^2]'\n"
      << "plot " << gp_quote(csv)
      << " every ::1 using ($2 == 0 ? $1 : 1/0):4 with points pt 7 ps 0.4 lc rgb '#8888bb' "
         "title 'learning episode', \\\n     '' every ::1 using ($2 == 1 ? $1 : 1/0):4 with "
         "points pt 7 ps 1.2 lc rgb '#cc0000' title 'controller test'"
      << (xi_v > 0.0 ? format(", \\\n     %.17g with lines dt 2 lc rgb 'black' title 'threshold xi_{v}'", xi_v)
                     : std::string())
      << "\n"
      << "set xlabel 'learning episodes'\n"
      << "set ylabel 'MSE(omega) [(rad/s)^2]'\n"
      << "plot " << gp_quote(csv)
      << " every ::1 using ($2 == 0 ? $1 : 1/0):5 with points pt 7 ps 0.4 lc rgb '#8888bb' "
         "title 'learning episode', \\\n     '' every ::1 using ($2 == 1 ? $1 : 1/0):5 with "
         "points pt 7 ps 1.2 lc rgb '#cc0000' title 'controller test'"
      << (xi_omega > 0.0
              ? format(", \\\n     %.17g with lines dt 2 lc rgb 'black' title 'threshold xi_{omega}'", xi_omega)
              : std::string())
      << "\n"
      << "unset multiplot\n";
    if (!s) return {false, "cannot write the gnuplot script '" + script.string() + "'"};
  }
  std::error_code ec;
  fs::remove(png, ec);
  if (PlotStatus st = run_gnuplot(exe, script, log); !st.ok) return st;
  if (!fs::exists(png, ec) || fs::file_size(png, ec) == 0) {
    return {false, "gnuplot wrote no " + png.string() + "; its output is in " + log.string()};
  }
  fs::remove(log, ec);
  return {};
}

TrainReport train(const TrainOptions& o, const ProgressCallback& progress) {
  check_options(o);
  brains::TrainerParams tp = o.trainer;
  tp.seed = o.seed;
  if (o.max_episodes > 0) tp.max_episodes = o.max_episodes;
  if (o.xi_v > 0.0) tp.xi_v = o.xi_v;
  if (o.xi_omega > 0.0) tp.xi_omega = o.xi_omega;

  PlantEnvironment env(o.env);
  for (const plant::FaultSpec& f : o.faults) {
    const plant::FaultStatus st = env.inject(f);
    if (!st.ok) throw std::invalid_argument("train: " + st.message);
  }
  brains::AgentTeam team(o.learner, o.seed);
  if (o.initial) brains::load_controller(*o.initial, team);
  brains::Trainer trainer(team, env, tp);

  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&t0] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  int learning = 0;
  const brains::TrainingResult res = trainer.train([&](const brains::EpisodeRecord& r) {
    if (!r.test) ++learning;
    if (progress) progress(TrainProgress{r, learning, tp.max_episodes, elapsed()});
  });
  TrainReport rep;
  rep.wall_s = elapsed();
  rep.converged = res.converged;
  rep.learning_episodes = res.learning_episodes;
  rep.test_mse_v = res.test_mse_v;
  rep.test_mse_omega = res.test_mse_omega;
  rep.xi_v = tp.xi_v;
  rep.xi_omega = tp.xi_omega;
  rep.curve = res.curve;
  for (const auto& r : rep.curve) rep.tests += r.test ? 1 : 0;

  rep.controller =
      brains::export_controller(team, format("marc-train-seed%llu", static_cast<unsigned long long>(o.seed)));
  auto& pv = rep.controller.provenance;
  pv.created_utc = marc::utc_now();
  pv.seed = o.seed;
  if (o.initial) pv.parent_id = o.initial->id;
  pv.notes = format(
      "marc train: %d learning episodes, %d tests, test MSE v %.6g (m/s)^2 omega %.6g (rad/s)^2 "
      "(xi %.3g / %.3g), %s, wall %.2f s; rate %.3g momentum %.3g sigma %.3g, action filter "
      "learning %s test %s, %zu training faults",
      rep.learning_episodes, rep.tests, rep.test_mse_v, rep.test_mse_omega, tp.xi_v, tp.xi_omega,
      rep.converged ? "converged" : "NOT converged", rep.wall_s, o.learner.rate, o.learner.momentum, o.learner.sigma,
      o.env.learning_action_filter ? "on" : "off", o.env.test_action_filter ? "on" : "off", o.faults.size());
  rep.controller.metrics.learning_episodes = rep.learning_episodes;
  rep.controller.metrics.mse_v = rep.test_mse_v;
  rep.controller.metrics.mse_omega = rep.test_mse_omega;
  rep.controller.metrics.converged = rep.converged;

  if (o.evaluate_case1) {
    GoalTaskOptions g;
    g.sim = o.env.sim;
    g.sim.goal_x = 35.0;
    g.sim.goal_y = 35.0;
    g.sim.seed = o.seed;
    g.action_filter = o.env.test_action_filter;
    rep.case1 = run_goal_task(team, g);
    rep.case1_fbl = run_goal_task_fbl(g);
    g.stop_at_goal = true;
    rep.case1_stop = run_goal_task(team, g);
  }

  if (!o.out_dir.empty()) {
    std::error_code ec;
    fs::create_directories(o.out_dir, ec);
    if (ec) {
      throw std::runtime_error("train: cannot create the output directory '" + o.out_dir.string() +
                               "': " + ec.message());
    }
    rep.controller_file = o.out_dir / o.controller_file;
    brains::save_controller(rep.controller, rep.controller_file);
    rep.curve_csv = o.out_dir / o.curve_csv;
    write_curve_csv(rep.curve, rep.curve_csv);
    if (o.write_png) {
      const fs::path png = o.out_dir / o.curve_png;
      const PlotStatus st = plot_curve(rep.curve_csv, png, o.gnuplot, tp.xi_v, tp.xi_omega);
      if (st.ok) {
        rep.curve_png = png;
      } else {
        rep.png_error = st.message;
      }
    }
  }
  return rep;
}

}  // namespace marc::train
