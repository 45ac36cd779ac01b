// Brains benchmarks. Google Benchmark by default; with --json-lines prints one JSON object per
// line {"suite":"brains","metric":...,"value":...,"unit":...} with medians over repetitions.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/fuzzy_art.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/brains/synthetic.hpp"
#include "marc/brains/wavelet.hpp"
#include "marc/train/train.hpp"

namespace mb = marc::brains;

namespace {

// Pre-generated samples so the benchmark measures the monitor, not the generator.
std::vector<mb::MonitorSample> make_samples(std::size_t n) {
  mb::SyntheticSensors s(1);
  std::vector<mb::MonitorSample> v;
  v.reserve(n);
  for (std::size_t i = 0; i < n; ++i) v.push_back(s.next());
  return v;
}

// One monitor window: 64 pushes, the last triggers the analysis of all 7 networks.
struct MonitorFixture {
  mb::Monitor monitor;
  std::vector<mb::MonitorSample> samples = make_samples(64 * 64);
  std::size_t pos = 0;
  MonitorFixture() {
    for (std::size_t i = 0; i < 64 * 4; ++i) (void)monitor.push(samples[i]);
  }
  void one_window() {
    for (std::size_t i = 0; i < mb::kMonitorWindow; ++i) {
      (void)monitor.push(samples[pos]);
      pos = (pos + 1) % samples.size();
    }
  }
};

struct PolicyFixture {
  mb::AgentTeam team{mb::LearnerParams{}, 7};
  std::array<double, 4> act{};
  double t = 0;
  void one_step() {
    t += 0.01;
    team.step(1.0 + 0.1 * std::sin(t), 0.2, 0.1 * std::cos(t), -0.05, true, act);
  }
};

void BM_MonitorWindow(benchmark::State& state) {
  MonitorFixture f;
  for (auto _ : state) {
    f.one_window();
    benchmark::DoNotOptimize(f.monitor.last());
  }
}
BENCHMARK(BM_MonitorWindow)->Unit(benchmark::kMicrosecond);

void BM_PolicyStep4Agents(benchmark::State& state) {
  PolicyFixture f;
  for (auto _ : state) {
    f.one_step();
    benchmark::DoNotOptimize(f.act);
  }
}
BENCHMARK(BM_PolicyStep4Agents)->Unit(benchmark::kNanosecond);

void BM_Wavedec64(benchmark::State& state) {
  mb::MultilevelDwt dwt(64, 4);
  std::vector<double> x(64);
  for (std::size_t i = 0; i < 64; ++i) x[i] = std::sin(0.1 * static_cast<double>(i));
  for (auto _ : state) {
    dwt.decompose(x);
    benchmark::DoNotOptimize(dwt.coeffs().data());
  }
}
BENCHMARK(BM_Wavedec64)->Unit(benchmark::kNanosecond);

// `marc train` with its defaults on the plant until the thresholds are met (one core, in-process).
marc::train::TrainReport train_to_thresholds(std::uint64_t seed) {
  marc::train::TrainOptions o;
  o.seed = seed;
  o.evaluate_case1 = false;
  return marc::train::train(o);
}

void BM_TrainToThresholds(benchmark::State& state) {
  std::uint64_t seed = 1;
  for (auto _ : state) {
    const auto r = train_to_thresholds(seed++);
    state.counters["episodes"] = r.learning_episodes;
    state.counters["converged"] = r.converged ? 1 : 0;
  }
}
BENCHMARK(BM_TrainToThresholds)->Iterations(1)->Unit(benchmark::kSecond);

template <typename F>
double median_ns(F&& f, int reps, int inner) {
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(reps));
  for (int r = 0; r < reps; ++r) {
    const auto a = std::chrono::steady_clock::now();
    for (int i = 0; i < inner; ++i) f();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::nano>(b - a).count() / inner);
  }
  std::nth_element(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(t.size() / 2), t.end());
  return t[t.size() / 2];
}

int json_lines() {
  MonitorFixture m;
  PolicyFixture p;
  mb::MultilevelDwt dwt(64, 4);
  std::vector<double> x(64, 1.0);
  for (int i = 0; i < 50; ++i) m.one_window();  // warm-up
  const double window_us = median_ns([&] { m.one_window(); }, 201, 5) / 1000.0;
  const double step_us = median_ns([&] { p.one_step(); }, 201, 1000) / 1000.0;
  const double wavedec_us = median_ns([&] { dwt.decompose(x); }, 201, 100) / 1000.0;
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"monitor_window_7_networks\",\"value\":%.3f,"
      "\"unit\":\"us\"}\n",
      window_us);
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"policy_step_4_agents\",\"value\":%.4f,"
      "\"unit\":\"us\"}\n",
      step_us);
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"wavedec_db4_64_level4\",\"value\":%.4f,"
      "\"unit\":\"us\"}\n",
      wavedec_us);
  std::fflush(stdout);
  // Training wall time to the thresholds: median over 3 seeds (a run that does not converge
  // counts with its full time and is reported in train_runs_converged).
  std::vector<double> wall;
  std::vector<double> episodes;
  int converged = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto r = train_to_thresholds(seed);
    wall.push_back(r.wall_s);
    episodes.push_back(r.learning_episodes);
    converged += r.converged ? 1 : 0;
  }
  std::sort(wall.begin(), wall.end());
  std::sort(episodes.begin(), episodes.end());
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"train_wall_to_thresholds\",\"value\":%.2f,"
      "\"unit\":\"s\"}\n",
      wall[1]);
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"train_episodes_to_thresholds\",\"value\":%.0f,"
      "\"unit\":\"episodes\"}\n",
      episodes[1]);
  std::printf(
      "{\"suite\":\"brains\",\"metric\":\"train_runs_converged\",\"value\":%d,"
      "\"unit\":\"runs of 3\"}\n",
      converged);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json-lines") == 0) return json_lines();
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
