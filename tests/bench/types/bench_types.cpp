// The cost of the bus edge's structural check (marc::types::cdr_check) against the decode it
// guards: per sample type, ns per sample of fastcdr's deserialize alone (baseline) and of
// cdr_check + deserialize (what every Fast DDS reader and `marc play` now run), medians over
// repetitions, and the heap allocations of one check.
//
//   marc_bench_types [--repetitions N] [--samples N]    one JSON object per line:
//       {"suite":"types","metric":...,"value":...,"unit":...,"baseline":...,"ratio":...}
#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "marc/types/types.hpp"
#include "support/alloc_counter.hpp"

using namespace marc;

namespace {

template <class T>
bool fastcdr_only(const std::vector<std::uint8_t>& b, T& out) {
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(const_cast<std::uint8_t*>(b.data())), b.size());
  eprosima::fastcdr::Cdr des(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  des.read_encapsulation();
  out.deserialize(des);
  return true;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <class F>
double ns_per(int samples, F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < samples; ++i) f();
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / samples;
}

template <class T>
void run(const char* name, int reps, int samples) {
  T s;
  types::fill_pattern(s, 7);
  const auto& e = types::entry_of<T>();
  std::vector<std::uint8_t> b;
  e.serialize(&s, b);
  T out;
  std::vector<double> base, guarded, check;
  volatile bool sink = false;
  for (int r = 0; r < reps; ++r) {
    base.push_back(ns_per(samples, [&] { sink = fastcdr_only(b, out); }));
    guarded.push_back(ns_per(samples, [&] { sink = e.deserialize(b.data(), b.size(), &out); }));
    check.push_back(ns_per(samples, [&] { sink = types::cdr_check<T>(b.data(), b.size()); }));
  }
  (void)sink;
  const double mb = median(base), mg = median(guarded), mc = median(check);
  std::printf(
      "{\"suite\":\"types\",\"metric\":\"%s_decode_checked_ns\",\"value\":%.1f,\"unit\":\"ns\","
      "\"baseline\":%.1f,\"ratio\":%.3f}\n",
      name, mg, mb, mg / mb);
  std::printf(
      "{\"suite\":\"types\",\"metric\":\"%s_cdr_check_ns\",\"value\":%.1f,\"unit\":\"ns\","
      "\"baseline\":%.1f,\"ratio\":%.3f}\n",
      name, mc, mb, mc / mb);
  const auto before = test::allocation_count();
  sink = types::cdr_check<T>(b.data(), b.size());
  std::printf("{\"suite\":\"types\",\"metric\":\"%s_cdr_check_allocations\",\"value\":%llu,\"unit\":\"count\"}\n", name,
              static_cast<unsigned long long>(test::allocation_count() - before));
  std::printf("{\"suite\":\"types\",\"metric\":\"%s_payload_bytes\",\"value\":%zu,\"unit\":\"bytes\"}\n", name,
              b.size());
}

}  // namespace

int main(int argc, char** argv) {
  int reps = 7, samples = 100000;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--repetitions")
      reps = std::max(1, std::stoi(argv[i + 1]));
    else if (a == "--samples")
      samples = std::max(1, std::stoi(argv[i + 1]));
    else {
      std::fprintf(stderr, "marc_bench_types: unknown option %s (--repetitions N, --samples N)\n", a.c_str());
      return 2;
    }
  }
  run<sensors::PlantTick>("plant_tick", reps, samples);
  run<estimation::StateEstimate>("state_estimate", reps, samples);
  run<estimation::Reference>("reference", reps, samples);
  run<agents::AgentStatus>("agent_status", reps, samples);
  run<control::Controller>("controller", reps, samples / 10);
  run<monitor::MonitorSnapshot>("monitor_snapshot", reps, samples / 100);
  return 0;
}
