// marc-odometer: an agent of your own on marc's bus. It joins a running system's domain as a
// DDS participant of either vendor, reads the state estimate (marc/estimation/state) the way
// marc's own tools do (best effort, volatile, no deadline: it matches the writers of a realtime
// and of a lockstep system alike), and prints how far the estimate moved and its mean speed (the
// estimate's position is noisy from step to step, ~0.1 m, so a sum of steps would mostly be noise).
//
//   marc-odometer [--dds fastdds|cyclonedds] [--domain N] [--count N] [--timeout S]
//
// Exit 0 once --count estimates arrived, 1 when --timeout passed first, 2 on a usage error.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <optional>
#include <string>

#include "marc/bus/bus.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"

namespace {

struct Args {
  std::optional<std::string> dds;
  std::optional<int> domain;
  long count = 100;
  double timeout_s = 60.0;
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) throw std::invalid_argument(k + " needs a value (see the header of odometer.cpp)");
    const std::string v = argv[++i];
    if (k == "--dds") {
      a.dds = v;
    } else if (k == "--domain") {
      a.domain = std::stoi(v);
    } else if (k == "--count") {
      a.count = std::stol(v);
    } else if (k == "--timeout") {
      a.timeout_s = std::stod(v);
    } else {
      throw std::invalid_argument("unknown option " + k + " (--dds, --domain, --count, --timeout)");
    }
  }
  if (a.count < 1) throw std::invalid_argument("--count must be at least 1");
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  namespace bus = marc::bus;
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // a line at a time, also into a file or a pipe
  Args a;
  try {
    a = parse(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc-odometer: %s\n", e.what());
    return 2;
  }
  try {
    auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
    const int domain = bus::resolve_domain(a.domain);
    auto part = bus::make_participant({bus::resolve_vendor(a.dds), domain, "odometer"}, qos);
    bus::Waker waker;
    const std::string topic(marc::topics::kEstimate.name);
    bus::Reader<marc::estimation::StateEstimate> reader(
        *part, topic, bus::tool_qos(*qos, topic, bus::Reliability::kBestEffort, bus::Durability::kVolatile),
        bus::ReaderHooks{&waker});
    std::printf("odometer on %s domain %d, QoS file %s\n", std::string(bus::to_string(part->vendor())).c_str(), domain,
                bus::QosFile::default_path().c_str());
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.timeout_s);
    long n = 0;
    double sum_vx = 0.0;
    std::optional<marc::estimation::StateEstimate> first, last;
    marc::estimation::StateEstimate e;
    while (n < a.count && std::chrono::steady_clock::now() < deadline) {
      waker.wait_for(std::chrono::milliseconds(100));
      while (n < a.count && reader.take(e)) {
        if (!first) first = e;
        last = e;
        sum_vx += e.vx();
        ++n;
      }
    }
    if (!last) {
      std::printf("odometer: no estimate in %.1f s\n", a.timeout_s);
      return 1;
    }
    std::printf(
        "odometer: %ld estimates, steps %llu..%llu, moved %.3f m to x %.3f y %.3f, mean vx %.3f m/s; rejected %llu\n",
        n, static_cast<unsigned long long>(first->stamp().step()),
        static_cast<unsigned long long>(last->stamp().step()),
        std::hypot(last->x() - first->x(), last->y() - first->y()), last->x(), last->y(),
        sum_vx / static_cast<double>(n), static_cast<unsigned long long>(reader.stats().rejected));
    return n >= a.count ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc-odometer: %s\n", e.what());
    return 2;
  }
}
