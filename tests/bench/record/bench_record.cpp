// marc_bench_record: what `marc record` can sustain on one core, without DDS. Realistic messages:
// StateEstimate samples of a moving rover (slowly changing doubles, a step counter), serialised
// to XCDR1 with their TypeEntry as the recorder does, written into MCAP files in /tmp.
//
//   marc_bench_record [--messages N] [--repetitions R]    one JSON object per line:
//     {"suite":"record","metric":...,"value":...,"unit":...}  (medians over R repetitions)
//
// Metrics: write_zstd (pre-serialised messages into McapWriter, zstd level 3, 1 MiB chunks),
// serialize_write_zstd (the recorder's per-sample path: serialise + write), write_lz4,
// write_none, read_zstd (McapReader, log-time order), bytes_per_msg and zstd_ratio.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "marc/record/reader.hpp"
#include "marc/record/writer.hpp"
#include "marc/types/types.hpp"

namespace {

using Clock = std::chrono::steady_clock;

marc::estimation::StateEstimate sample(std::uint64_t i) {
  marc::estimation::StateEstimate s;
  const double t = static_cast<double>(i) * 0.01;
  s.stamp().step(i);
  s.stamp().sim_time(t);
  s.x(2.0 * std::cos(0.05 * t) + 0.01 * t);
  s.y(2.0 * std::sin(0.05 * t));
  s.theta(0.05 * t);
  s.vx(0.8 + 0.05 * std::sin(t));
  s.omega(0.05 + 0.01 * std::cos(0.3 * t));
  for (std::size_t k = 0; k < 11; ++k) s.error_states()[k] = 1e-3 * std::sin(t + static_cast<double>(k));
  for (std::size_t k = 0; k < 16; ++k)
    s.covariance_diag()[k] = 1e-2 / (1.0 + 0.001 * t) + 1e-4 * static_cast<double>(k);
  s.v_left(s.vx() - 0.1 * s.omega());
  s.v_right(s.vx() + 0.1 * s.omega());
  s.sensors_in_use(63);
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void line(const char* metric, double value, const char* unit) {
  std::printf("{\"suite\":\"record\",\"metric\":\"%s\",\"value\":%.6g,\"unit\":\"%s\"}\n", metric, value, unit);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t n = 500000;
  int reps = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--messages" && i + 1 < argc)
      n = std::strtoull(argv[++i], nullptr, 10);
    else if (a == "--repetitions" && i + 1 < argc)
      reps = std::max(1, std::atoi(argv[++i]));
    else if (a == "--json-lines")
      continue;
    else {
      std::fprintf(stderr, "usage: marc_bench_record [--messages N] [--repetitions R]\n");
      return 2;
    }
  }
  const auto& type = marc::types::entry_of<marc::estimation::StateEstimate>();
  constexpr std::size_t kPattern = 4096;
  std::vector<marc::estimation::StateEstimate> samples;
  std::vector<std::vector<std::uint8_t>> payloads(kPattern);
  for (std::size_t i = 0; i < kPattern; ++i) {
    samples.push_back(sample(i));
    type.serialize(&samples.back(), payloads[i]);
  }
  const std::string idl(marc::types::idl_text());
  const auto path =
      std::filesystem::temp_directory_path() / ("marc_bench_record_" + std::to_string(::getpid()) + ".mcap");

  // One run: n messages over 8 channels; returns msg/s of CPU time (one core).
  auto run = [&](marc::record::Compression c, bool serialise) {
    marc::record::WriterOptions o;
    o.compression = c;
    marc::record::McapWriter w(path, o);
    const auto schema = w.add_schema(std::string(type.name), "omgidl", idl);
    std::uint16_t ch[8];
    for (int k = 0; k < 8; ++k) ch[k] = w.add_channel(schema, "marc/estimation/state" + std::to_string(k), "cdr");
    std::vector<std::uint8_t> buf;
    const double c0 = cpu_seconds();
    const auto t0 = Clock::now();
    const std::uint64_t base = 1'700'000'000'000'000'000ULL;
    for (std::uint64_t i = 0; i < n; ++i) {
      const std::size_t k = i % kPattern;
      const std::vector<std::uint8_t>* p = &payloads[k];
      if (serialise) {
        samples[k].stamp().step(i);
        type.serialize(&samples[k], buf);
        p = &buf;
      }
      const std::uint64_t t = base + i * 125'000;  // 8 kHz in all
      w.write(ch[i % 8], static_cast<std::uint32_t>(i / 8), t, t - 50'000, p->data(), p->size());
    }
    w.close();
    const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
    const double cpu = cpu_seconds() - c0;
    // One thread: CPU time is the one core's time (wall time when the clock is too coarse).
    return static_cast<double>(n) / (cpu > 0.01 ? cpu : wall);
  };

  std::vector<double> zstd, ser, lz4, none, read;
  std::uint64_t zstd_size = 0, none_size = 0;
  for (int r = 0; r < reps; ++r) {
    zstd.push_back(run(marc::record::Compression::Zstd, false));
    zstd_size = std::filesystem::file_size(path);
    const auto t0 = Clock::now();
    marc::record::McapReader reader(path);
    std::uint64_t got = 0;
    reader.for_each_message([&](const marc::record::MessageView&) { return ++got, true; });
    read.push_back(static_cast<double>(got) / std::chrono::duration<double>(Clock::now() - t0).count());
    ser.push_back(run(marc::record::Compression::Zstd, true));
    lz4.push_back(run(marc::record::Compression::Lz4, false));
    none.push_back(run(marc::record::Compression::None, false));
    none_size = std::filesystem::file_size(path);
  }
  std::filesystem::remove(path);
  line("write_zstd", median(zstd), "msg/s");
  line("serialize_write_zstd", median(ser), "msg/s");
  line("write_lz4", median(lz4), "msg/s");
  line("write_none", median(none), "msg/s");
  line("read_zstd", median(read), "msg/s");
  line("bytes_per_msg", static_cast<double>(payloads[0].size()), "B");
  line("zstd_ratio", static_cast<double>(none_size) / static_cast<double>(zstd_size), "x");
  line("target_write_zstd", 50000, "msg/s");
  return 0;
}
