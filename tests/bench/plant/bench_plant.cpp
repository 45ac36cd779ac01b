// Plant benchmarks: cost of one in-process step (rover + sensors + encoder filters + EKF +
// navigator), of its parts, and of the closed loop with Fbl and the action filter.
//
//   marc_bench_plant                 Google Benchmark output (all Google Benchmark flags work)
//   marc_bench_plant --json-lines    one JSON object per line:
//       {"suite":"plant","metric":...,"value":...,"unit":...}
//     values are medians over repetitions (--repetitions=N, default 7; --steps=N per repetition,
//     default 200000).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "marc/plant/simulation.hpp"
#include "support/alloc_counter.hpp"

namespace {

using marc::plant::EkfMeasurement;
using marc::plant::IntegratedEkf;
using marc::plant::Motor4;
using marc::plant::Rover;
using marc::plant::Simulation;
using marc::plant::SimulationConfig;

constexpr int kPattern = 1024;

std::array<Motor4, kPattern> make_pattern() {
  std::array<Motor4, kPattern> p{};
  for (int i = 0; i < kPattern; ++i) {
    const double t = i * 0.01;
    const double base = 0.6 + 0.3 * std::sin(0.7 * t);
    const double diff = 0.5 * std::sin(1.3 * t);
    p[static_cast<std::size_t>(i)] = {base - diff, base - diff, base + diff, base + diff};
  }
  return p;
}

const std::array<Motor4, kPattern>& pattern() {
  static const std::array<Motor4, kPattern> p = make_pattern();
  return p;
}

SimulationConfig bench_config() {
  SimulationConfig c;
  c.seed = 12345;
  return c;
}

/// Recorded EKF inputs so the filter can be timed alone.
struct EkfTrace {
  std::vector<EkfMeasurement> z;
  std::vector<Motor4> u;
};

EkfTrace record_ekf_inputs(int n) {
  EkfTrace t;
  t.z.reserve(static_cast<std::size_t>(n));
  t.u.reserve(static_cast<std::size_t>(n));
  Simulation sim(bench_config());
  for (int i = 0; i < n; ++i) {
    const Motor4& u = pattern()[static_cast<std::size_t>(i % kPattern)];
    const auto& o = sim.step(u);
    t.z.push_back(marc::plant::ekf_measurement(o.sensors, sim.encoder_fusion(), sim.config().rover.r));
    t.u.push_back(u);
  }
  return t;
}

// ---- Google Benchmark ---------------------------------------------------------------

void BM_SimulationStep(benchmark::State& state) {
  Simulation sim(bench_config());
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.step(pattern()[i++ % kPattern]).estimate.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SimulationStep);

void BM_ClosedLoopFblFiltered(benchmark::State& state) {
  Simulation sim(bench_config());
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.step(sim.filter_action(sim.fbl_action())).estimate.data());
    if (sim.output().reference.goal_reached) {
      sim.reset();
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ClosedLoopFblFiltered);

void BM_RoverStep(benchmark::State& state) {
  Rover rover(marc::plant::RoverParams{}, marc::plant::MotorParams{}, 2);
  const Motor4 gain{1, 1, 1, 1};
  std::size_t i = 0;
  for (auto _ : state) {
    rover.step(pattern()[i++ % kPattern], gain, marc::plant::kTs);
    benchmark::DoNotOptimize(rover.state().data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RoverStep);

void BM_EkfPredictUpdate(benchmark::State& state) {
  const EkfTrace t = record_ekf_inputs(4096);
  IntegratedEkf ekf(marc::plant::EkfConfig{});
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ % t.z.size();
    ekf.predict(t.u[k]);
    ekf.update(t.z[k]);
    benchmark::DoNotOptimize(ekf.x().data());
    if (k == t.z.size() - 1) {
      ekf.reset(marc::plant::RoverVector::Zero());
    }
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_EkfPredictUpdate);

// ---- JSON-lines driver --------------------------------------------------------------

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <class F>
double time_ns_per_step(F&& body, int steps) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) {
    body(i);
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / steps;
}

void emit(const char* metric, double value, const char* unit) {
  std::printf("{\"suite\":\"plant\",\"metric\":\"%s\",\"value\":%.6g,\"unit\":\"%s\"}\n", metric, value, unit);
}

int run_json_lines(int reps, int steps) {
  std::vector<double> sim_ns, loop_ns, rover_ns, ekf_ns, allocs;
  const EkfTrace trace = record_ekf_inputs(steps);
  for (int r = 0; r < reps; ++r) {
    {
      Simulation sim(bench_config());
      for (int i = 0; i < 1000; ++i) {
        sim.step(pattern()[static_cast<std::size_t>(i % kPattern)]);
      }
      const std::uint64_t a0 = marc::test::allocation_count();
      const double ns =
          time_ns_per_step([&](int i) { sim.step(pattern()[static_cast<std::size_t>(i % kPattern)]); }, steps);
      const std::uint64_t a1 = marc::test::allocation_count();
      sim_ns.push_back(ns);
      allocs.push_back(static_cast<double>(a1 - a0) / steps);
    }
    {
      Simulation sim(bench_config());
      loop_ns.push_back(time_ns_per_step(
          [&](int) {
            sim.step(sim.filter_action(sim.fbl_action()));
            if (sim.output().reference.goal_reached) {
              sim.reset();
            }
          },
          steps));
    }
    {
      Rover rover(marc::plant::RoverParams{}, marc::plant::MotorParams{}, 2);
      const Motor4 gain{1, 1, 1, 1};
      rover_ns.push_back(time_ns_per_step(
          [&](int i) { rover.step(pattern()[static_cast<std::size_t>(i % kPattern)], gain, marc::plant::kTs); },
          steps));
      benchmark::DoNotOptimize(rover.state().data());
    }
    {
      IntegratedEkf ekf(marc::plant::EkfConfig{});
      ekf_ns.push_back(time_ns_per_step(
          [&](int i) {
            ekf.predict(trace.u[static_cast<std::size_t>(i)]);
            ekf.update(trace.z[static_cast<std::size_t>(i)]);
          },
          steps));
      benchmark::DoNotOptimize(ekf.x().data());
    }
  }
  const double sim = median(sim_ns);
  const double ekf = median(ekf_ns);
  emit("step_rate_plant_sensors_ekf", 1e9 / sim, "steps/s");
  emit("step_time_plant_sensors_ekf", sim, "ns");
  emit("step_time_rover_rk4", median(rover_ns), "ns");
  emit("step_time_ekf", ekf, "ns");
  emit("ekf_share", ekf / sim, "fraction");
  emit("step_rate_closed_loop_fbl_filter", 1e9 / median(loop_ns), "steps/s");
  emit("allocations_per_step", median(allocs), "allocs/step");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  bool json = false;
  int reps = 7;
  int steps = 200000;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json-lines") {
      json = true;
    } else if (a.rfind("--repetitions=", 0) == 0) {
      reps = std::max(1, std::stoi(a.substr(14)));
    } else if (a.rfind("--steps=", 0) == 0) {
      steps = std::max(1000, std::stoi(a.substr(8)));
    } else {
      rest.push_back(argv[i]);
    }
  }
  if (json) {
    return run_json_lines(reps, steps);
  }
  int n = static_cast<int>(rest.size());
  benchmark::Initialize(&n, rest.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
