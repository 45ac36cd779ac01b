// `marc train`: determinism, learning on the plant, the trained controller on case 1 (vs Fbl)
// and under the monitor, the files (controller JSON, CSV, PNG) and the CLI's exit status.
#include "marc/train/train.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "marc/train/monitor_input.hpp"
#include "marc/train/train_cli.hpp"
#include "support/trained.hpp"

namespace marc::train {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("marc_train_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out(1);
  for (char c : line) {
    if (c == sep) {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

// A small budget: runs to max_episodes (thresholds unreachable), two controller tests.
TrainOptions small_budget(std::uint64_t seed) {
  TrainOptions o;
  o.seed = seed;
  o.max_episodes = 30;
  o.trainer.test_every = 15;
  o.xi_v = 1e-9;
  o.xi_omega = 1e-9;
  o.evaluate_case1 = false;
  return o;
}

bool same_curve(const std::vector<brains::EpisodeRecord>& a, const std::vector<brains::EpisodeRecord>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& x = a[i];
    const auto& y = b[i];
    if (x.index != y.index || x.test != y.test || x.steps != y.steps ||
        std::memcmp(&x.mse_v, &y.mse_v, sizeof(double)) != 0 ||
        std::memcmp(&x.mse_omega, &y.mse_omega, sizeof(double)) != 0 ||
        std::memcmp(&x.v_ref, &y.v_ref, sizeof(double)) != 0 ||
        std::memcmp(&x.omega_ref, &y.omega_ref, sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

TEST(Train, SameSeedGivesABitIdenticalControllerAndCurve) {
  TrainOptions o = small_budget(5);
  o.out_dir = fresh_dir("det_a");
  o.write_png = false;
  const TrainReport a = train(o);
  o.out_dir = fresh_dir("det_b");
  const TrainReport b = train(o);
  ASSERT_EQ(a.curve.size(), 32u);  // 30 learning episodes + 2 tests
  // marc train turns the early termination off (train.cpp, docs/brains.md §5): every learning
  // episode runs the whole 4000-step horizon.
  ASSERT_FALSE(o.trainer.terminate_on_reach);
  for (const auto& r : a.curve) {
    if (!r.test) {
      EXPECT_EQ(r.steps, o.trainer.horizon) << "learning episode " << r.index;
    }
  }
  EXPECT_EQ(o.trainer.horizon, 4000);
  ASSERT_EQ(a.controller.weights.size(), 100u);
  EXPECT_EQ(std::memcmp(a.controller.weights.data(), b.controller.weights.data(),
                        a.controller.weights.size() * sizeof(double)),
            0);
  EXPECT_TRUE(same_curve(a.curve, b.curve));
  EXPECT_EQ(read_text(a.curve_csv), read_text(b.curve_csv));
  const TrainReport c = train(small_budget(6));
  EXPECT_NE(std::memcmp(a.controller.weights.data(), c.controller.weights.data(),
                        a.controller.weights.size() * sizeof(double)),
            0);
  EXPECT_FALSE(same_curve(a.curve, c.curve));
  fs::remove_all(a.curve_csv.parent_path());
  fs::remove_all(b.curve_csv.parent_path());
}

// Trains once with the defaults (thresholds of docs/brains.md) and checks what the result is
// for: the learning curve, the case-1 task against Fbl, the files, and the monitor's view of
// the learned controller's runs.
TEST(Train, DefaultTrainingConvergesAndTheControllerDrivesCaseOne) {
  TrainOptions o;
  o.seed = 1;
  o.out_dir = fresh_dir("default");
  o.write_png = false;  // (TrainWritesPng)
  int progress_calls = 0;
  const TrainReport r = train(o, [&](const TrainProgress& p) {
    ++progress_calls;
    EXPECT_LE(p.learning_episodes, p.max_episodes);
  });
  std::printf(
      "[train] seed 1: converged %d after %d episodes (%d tests), test MSE v %.4f omega "
      "%.4f, wall %.1f s\n",
      r.converged ? 1 : 0, r.learning_episodes, r.tests, r.test_mse_v, r.test_mse_omega, r.wall_s);
  ASSERT_TRUE(r.converged);
  EXPECT_LT(r.test_mse_v, r.xi_v);
  EXPECT_LT(r.test_mse_omega, r.xi_omega);
  EXPECT_EQ(progress_calls, static_cast<int>(r.curve.size()));

  // The learner reduces the tracking MSE: first controller test vs last.
  const brains::EpisodeRecord* first = nullptr;
  const brains::EpisodeRecord* last = nullptr;
  for (const auto& e : r.curve) {
    if (!e.test) continue;
    if (first == nullptr) first = &e;
    last = &e;
  }
  ASSERT_NE(first, nullptr);
  EXPECT_LT(last->mse_v, 0.1 * first->mse_v);
  EXPECT_LT(last->mse_v + last->mse_omega, 0.2 * (first->mse_v + first->mse_omega));

  // Case 1 (goal 35 m, 35 m) with the kinematic loop, next to Fbl.
  ASSERT_TRUE(r.case1 && r.case1_stop && r.case1_fbl);
  std::printf(
      "[train] case 1 learned: goal flag %.2f s, error at flag %.3f m, at 60 s %.3f m "
      "(stopping at the goal %.3f m); Fbl: %.2f s, %.3f m\n",
      r.case1->t_goal, r.case1->error_at_goal, r.case1->final_error, r.case1_stop->final_error, r.case1_fbl->t_goal,
      r.case1_fbl->final_error);
  EXPECT_TRUE(r.case1->goal_reached);
  EXPECT_LT(r.case1->t_goal, 30.0);
  EXPECT_LT(r.case1->error_at_goal, 0.6);
  EXPECT_LT(r.case1_stop->final_error, 0.6);
  EXPECT_LT(r.case1->final_error, 4.0);  // creeps after the goal (docs/brains.md)
  for (std::uint64_t seed : {2u, 3u}) {
    GoalTaskOptions g;
    g.sim.seed = seed;
    g.stop_at_goal = true;
    const GoalTaskResult q = run_goal_task(r.controller, g);
    EXPECT_TRUE(q.goal_reached) << seed;
    EXPECT_LT(q.final_error, 0.6) << seed;
  }

  // Files: controller JSON (loads back to the same controller) and the CSV.
  ASSERT_FALSE(r.controller_file.empty());
  const brains::Controller loaded = brains::load_controller_file(r.controller_file);
  EXPECT_EQ(loaded, r.controller);
  EXPECT_EQ(loaded.provenance.seed, 1u);
  EXPECT_EQ(loaded.metrics.learning_episodes, r.learning_episodes);
  EXPECT_TRUE(loaded.metrics.converged);
  EXPECT_NE(loaded.provenance.notes.find("wall"), std::string::npos);
  std::ifstream csv(r.curve_csv);
  std::string line;
  ASSERT_TRUE(std::getline(csv, line));
  EXPECT_EQ(line, "episode,test,steps,mse_v,mse_omega,v_ref,omega_ref");
  std::size_t rows = 0;
  int tests = 0;
  while (std::getline(csv, line)) {
    const auto f = split(line, ',');
    ASSERT_EQ(f.size(), 7u) << line;
    const brains::EpisodeRecord& e = r.curve[rows];
    EXPECT_EQ(std::stoi(f[0]), e.index);
    EXPECT_EQ(f[1], e.test ? "1" : "0");
    EXPECT_EQ(std::stoi(f[2]), e.steps);
    EXPECT_EQ(std::stod(f[3]), e.mse_v);
    if (e.test) {
      ++tests;
      EXPECT_TRUE(f[5].empty() && f[6].empty()) << line;
    } else {
      EXPECT_EQ(std::stod(f[5]), e.v_ref);
    }
    ++rows;
  }
  EXPECT_EQ(rows, r.curve.size());
  EXPECT_EQ(tests, r.tests);

  // The monitor on the learned controller's fault-free runs: no alarm.
  int alarms = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    brains::Monitor monitor;
    MonitorFeed feed;
    GoalTaskOptions g;
    g.sim.seed = seed;
    (void)run_goal_task(r.controller, g, [&](const plant::StepOutput& out) {
      if (feed.push(monitor, out) && !monitor.last().all_default()) ++alarms;
    });
  }
  std::printf("[train] monitor on the learned controller, case 1, 20 seeds: %d alarms\n", alarms);
  EXPECT_EQ(alarms, 0);
  fs::remove_all(o.out_dir);
}

TEST(Train, WritesThePngWhenGnuplotExists) {
  if (find_program("gnuplot").empty()) {
    GTEST_SKIP() << "gnuplot not installed (Debian package gnuplot-nox)";
  }
  TrainOptions o = small_budget(3);
  o.out_dir = fresh_dir("png");
  const TrainReport r = train(o);
  ASSERT_TRUE(r.png_error.empty()) << r.png_error;
  ASSERT_FALSE(r.curve_png.empty());
  const std::string png = read_text(r.curve_png);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_TRUE(fs::exists(o.out_dir / "learning_curve.gp"));
  fs::remove_all(o.out_dir);
}

TEST(Train, MissingGnuplotFailsOnlyThePngAndNamesThePackage) {
  TrainOptions o = small_budget(3);
  o.max_episodes = 2;
  o.out_dir = fresh_dir("nognuplot");
  o.gnuplot = "/nonexistent/gnuplot";
  const TrainReport r = train(o);
  EXPECT_TRUE(r.curve_png.empty());
  EXPECT_NE(r.png_error.find("gnuplot-nox"), std::string::npos) << r.png_error;
  EXPECT_TRUE(fs::exists(r.controller_file));
  EXPECT_TRUE(fs::exists(r.curve_csv));
  fs::remove_all(o.out_dir);
}

TEST(Train, BadOptionsThrow) {
  TrainOptions o;
  o.max_episodes = -1;
  EXPECT_THROW((void)train(o), std::invalid_argument);
  o = TrainOptions{};
  o.faults.push_back({plant::FaultKind::kMotorLoss, plant::FaultTarget::kMotor1, 3.0, 0, 0, 0});
  EXPECT_THROW((void)train(o), std::invalid_argument);
}

TEST(TrainCli, ExitsNonZeroWhenNotConvergedAndWritesTheFiles) {
  CLI::App app{"test"};
  add_train_command(app);
  const fs::path out = fresh_dir("cli");
  const std::string out_s = out.string();
  const std::string json = (out / "train.json").string();
  std::vector<std::string> args{"marc", "train",   "--seed", "4", "--max-episodes", "2", "--out",
                                out_s,  "--quiet", "--json", json};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
    FAIL() << "2 episodes cannot converge: expected CLI::RuntimeError";
  } catch (const CLI::RuntimeError& e) {
    EXPECT_EQ(e.get_exit_code(), 1);
    EXPECT_EQ(app.exit(e), 1);
  }
  EXPECT_TRUE(fs::exists(out / "controller.json"));
  EXPECT_TRUE(fs::exists(out / "learning_curve.csv"));
  // --json says the same, written before the non-zero exit.
  std::ifstream jf(json);
  ASSERT_TRUE(jf) << json;
  const auto j = nlohmann::json::parse(jf);
  EXPECT_FALSE(j["converged"].get<bool>());
  EXPECT_EQ(j["seed"].get<std::uint64_t>(), 4u);
  EXPECT_LE(j["learning_episodes"].get<int>(), 2);
  EXPECT_EQ(j["controller_file"].get<std::string>(), (out / "controller.json").string());
  fs::remove_all(out);
}

// `marc train --help` shows what a plain `marc train` uses.
TEST(TrainCli, HelpShowsTheDefaults) {
  CLI::App app{"test"};
  add_train_command(app);
  const std::string help = app.get_subcommand("train")->help();
  // CLI11 prints "--seed UINT=1   random seed ...": the text after '=' up to a blank.
  const auto default_of = [&help](const std::string& option) {
    const auto at = help.find("  " + option + " ");
    if (at == std::string::npos) return std::string("(no ") + option + " in the help)";
    const std::string line = help.substr(at, help.find('\n', at) - at);
    const auto eq = line.find('=');
    if (eq == std::string::npos) return std::string("(no default on: ") + line + ")";
    return line.substr(eq + 1, line.find(' ', eq) - eq - 1);
  };
  EXPECT_EQ(default_of("--seed"), "1") << help;
  EXPECT_EQ(default_of("--out"), "train-out") << help;
  const brains::TrainerParams d = default_trainer_params();
  ASSERT_EQ(d.max_episodes, 4000);
  EXPECT_EQ(default_of("--max-episodes"), "4000") << help;
  EXPECT_EQ(default_of("--xi-v"), "0.04") << help;
  EXPECT_EQ(default_of("--xi-omega"), "0.16") << help;
  EXPECT_EQ(default_of("--quiet").rfind("(no default on:", 0), 0u);  // a flag: none shown
}

TEST(TrainCli, RejectsBadArguments) {
  CLI::App app{"test"};
  add_train_command(app);
  std::vector<std::string> args{"marc", "train", "--max-episodes", "-3"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  EXPECT_THROW(app.parse(static_cast<int>(argv.size()), argv.data()), CLI::ValidationError);
}

// The suite's first step (ctest fixture marc_trained, tests/unit/train/CMakeLists.txt): the
// cached controller made once, before the tests that use it start and would wait for it.
TEST(TrainedCache, Warm) {
  const auto file = test::cached_seed3_file();
  EXPECT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_EQ(brains::load_controller_file(file).weights.size(), 100u);
}

// tests/support/trained.hpp trains the seed-3 controller once per build of the libraries that
// make it and hands every later case the file: what the cases get must be what training makes, weight for
// weight (the JSON's doubles read back exactly), and the file must be reused, not retrained.
TEST(TrainedCache, TheCachedControllerIsTheOneTrainingMakesWeightForWeight) {
  const brains::Controller cached = test::trained_controller();
  const fs::path file = test::cached_seed3_file();
  const auto written = fs::last_write_time(file);
  const brains::Controller fresh = test::train_seed3().controller;
  EXPECT_EQ(cached.topology.inputs, fresh.topology.inputs);
  EXPECT_EQ(cached.topology.hidden, fresh.topology.hidden);
  EXPECT_EQ(cached.topology.outputs, fresh.topology.outputs);
  ASSERT_EQ(cached.weights.size(), fresh.weights.size());
  for (std::size_t i = 0; i < fresh.weights.size(); ++i) EXPECT_EQ(cached.weights[i], fresh.weights[i]) << i;
  EXPECT_EQ(cached.metrics.mse_v, fresh.metrics.mse_v);
  EXPECT_EQ(cached.metrics.learning_episodes, fresh.metrics.learning_episodes);
  // Asked again: the same file, not rewritten.
  EXPECT_EQ(test::cached_seed3_file(), file);
  EXPECT_EQ(fs::last_write_time(file), written);
  // A case's own copy.
  const fs::path dir = fresh_dir("cached");
  const fs::path copy = test::train_controller(dir);
  EXPECT_EQ(copy, dir / "train" / "controller.json");
  EXPECT_EQ(brains::load_controller_file(copy).weights, fresh.weights);
}

}  // namespace
}  // namespace marc::train
