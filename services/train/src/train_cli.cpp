#include "marc/train/train_cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "marc/base/text_file.hpp"
#include "marc/train/train.hpp"

namespace marc::train {

namespace {

// Start at the values a plain `marc train` uses, so that --help shows them.
struct Values {
  std::uint64_t seed = TrainOptions{}.seed;
  std::string out = "train-out";
  int max_episodes = default_trainer_params().max_episodes;
  double xi_v = default_trainer_params().xi_v;
  double xi_omega = default_trainer_params().xi_omega;
  bool quiet = false;
  std::string json;  // --json FILE
};

// Progress on stderr: a redrawn bar on a terminal, one line per controller test otherwise.
class ProgressPrinter {
 public:
  ProgressPrinter(bool quiet, double xi_v, double xi_omega)
      : quiet_(quiet), tty_(::isatty(STDERR_FILENO) == 1), xi_v_(xi_v), xi_w_(xi_omega) {}

  void operator()(const TrainProgress& p) {
    if (quiet_) return;
    if (p.record.test) {
      last_v_ = p.record.mse_v;
      last_w_ = p.record.mse_omega;
      has_test_ = true;
      if (!tty_) {
        std::fprintf(stderr,
                     "train: %4d episodes  test MSE v %.5f (xi %.3g)  omega %.5f (xi %.3g)  "
                     "%.1f s\n",
                     p.learning_episodes, p.record.mse_v, xi_v_, p.record.mse_omega, xi_w_, p.elapsed_s);
        return;
      }
    }
    if (!tty_ || (p.elapsed_s - last_draw_ < 0.1 && !p.record.test)) return;
    last_draw_ = p.elapsed_s;
    constexpr int kWidth = 28;
    const double frac = p.max_episodes > 0 ? static_cast<double>(p.learning_episodes) / p.max_episodes : 0.0;
    const int fill = std::clamp(static_cast<int>(std::lround(frac * kWidth)), 0, kWidth);
    std::string bar(static_cast<std::size_t>(fill), '#');
    bar.resize(kWidth, '.');
    // Upper bound: the run stops earlier when a test meets the thresholds.
    const double eta =
        p.learning_episodes > 0 ? p.elapsed_s / p.learning_episodes * (p.max_episodes - p.learning_episodes) : 0.0;
    std::fprintf(stderr, "\r[%s] %4d/%d episodes  %6.1f s  ETA <= %5.0f s", bar.c_str(), p.learning_episodes,
                 p.max_episodes, p.elapsed_s, eta);
    if (has_test_) std::fprintf(stderr, "  test MSE v %.4f omega %.4f", last_v_, last_w_);
    std::fprintf(stderr, "\033[K");
    std::fflush(stderr);
    drawn_ = true;
  }
  void finish() {
    if (drawn_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_;
  bool tty_;
  double xi_v_, xi_w_;
  double last_draw_ = -1.0;
  double last_v_ = 0.0, last_w_ = 0.0;
  bool has_test_ = false;
  bool drawn_ = false;
};

void print_goal(const char* who, const GoalTaskResult& r) {
  if (r.goal_reached) {
    std::printf(
        "  %-8s goal flag at %.2f s, within 1 m at %.2f s, final error %.3f m, "
        "MSE v %.4f omega %.4f\n",
        who, r.t_goal, r.t_within, r.final_error, r.mse_v, r.mse_omega);
  } else {
    std::printf("  %-8s goal NOT reached in 60 s, final error %.3f m\n", who, r.final_error);
  }
}

nlohmann::json goal_json(const GoalTaskResult& r) {
  return {{"goal_reached", r.goal_reached},
          {"t_goal_s", r.goal_reached ? nlohmann::json(r.t_goal) : nlohmann::json()},
          {"t_within_1m_s", r.goal_reached ? nlohmann::json(r.t_within) : nlohmann::json()},
          {"final_error_m", r.final_error},
          {"mse_v", r.mse_v},
          {"mse_omega", r.mse_omega}};
}

// --json FILE: what the summary lines say.
nlohmann::json summary_json(const Values& v, const TrainReport& r) {
  nlohmann::json j{{"seed", v.seed},
                   {"converged", r.converged},
                   {"learning_episodes", r.learning_episodes},
                   {"tests", r.tests},
                   {"wall_s", r.wall_s},
                   {"test_mse_v", r.test_mse_v},
                   {"test_mse_omega", r.test_mse_omega},
                   {"xi_v", r.xi_v},
                   {"xi_omega", r.xi_omega},
                   {"controller_file", r.controller_file.string()},
                   {"curve_csv", r.curve_csv.string()},
                   {"curve_png", r.curve_png.string()}};
  if (r.case1 && r.case1_fbl) j["case1"] = {{"learned", goal_json(*r.case1)}, {"fbl", goal_json(*r.case1_fbl)}};
  return j;
}

void run(const Values& v) {
  TrainOptions o;
  o.seed = v.seed;
  o.out_dir = v.out;
  o.max_episodes = v.max_episodes;
  o.xi_v = v.xi_v;
  o.xi_omega = v.xi_omega;
  const double xi_v = v.xi_v > 0.0 ? v.xi_v : o.trainer.xi_v;
  const double xi_w = v.xi_omega > 0.0 ? v.xi_omega : o.trainer.xi_omega;
  ProgressPrinter printer(v.quiet, xi_v, xi_w);
  const TrainReport r = train(o, [&printer](const TrainProgress& p) { printer(p); });
  printer.finish();
  std::printf("marc train (seed %llu): %s after %d learning episodes and %d tests, %.1f s wall\n",
              static_cast<unsigned long long>(v.seed), r.converged ? "converged" : "NOT converged", r.learning_episodes,
              r.tests, r.wall_s);
  std::printf("  test MSE v %.5f (m/s)^2 (xi_v %.3g), omega %.5f (rad/s)^2 (xi_omega %.3g)\n", r.test_mse_v, r.xi_v,
              r.test_mse_omega, r.xi_omega);
  if (r.case1 && r.case1_fbl) {
    std::printf("  case 1 (goal 35 m, 35 m, seed %llu):\n", static_cast<unsigned long long>(v.seed));
    print_goal("learned", *r.case1);
    if (r.case1_stop) {
      std::printf("  %-8s agents stop at the goal flag (thesis §6.4.2.1): final error %.3f m\n", "learned",
                  r.case1_stop->final_error);
    }
    print_goal("Fbl", *r.case1_fbl);
  }
  std::printf("  wrote %s, %s", r.controller_file.c_str(), r.curve_csv.c_str());
  if (!r.curve_png.empty()) std::printf(", %s", r.curve_png.c_str());
  std::printf("\n");
  if (!r.png_error.empty()) std::fprintf(stderr, "marc train: no PNG: %s\n", r.png_error.c_str());
  write_text(v.json, summary_json(v, r).dump(2), "train --json");
  std::fflush(stdout);
  if (!r.converged) throw CLI::RuntimeError(1);
}

}  // namespace

void add_train_command(CLI::App& app) {
  auto v = std::make_shared<Values>();
  auto* cmd = app.add_subcommand("train",
                                 "learn a controller on the simulated rover (in-process, no DDS): writes the "
                                 "controller JSON and the learning curves (CSV, PNG)");
  cmd->add_option("--seed", v->seed, "random seed (same seed, same controller)")->capture_default_str();
  cmd->add_option("--out", v->out, "output directory")->capture_default_str();
  cmd->add_option("--max-episodes", v->max_episodes, "learning episodes before giving up")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--xi-v", v->xi_v, "test MSE(v) threshold [(m/s)^2]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--xi-omega", v->xi_omega, "test MSE(omega) threshold [(rad/s)^2]")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_flag("--quiet", v->quiet, "no progress output");
  cmd->add_option("--json", v->json,
                  "also write the summary (convergence, test MSE, case 1 of both controllers, files) to FILE");
  cmd->callback([v] { run(*v); });
}

}  // namespace marc::train
