// The network faults of `marc chaos --net`: the hosts of a system as network namespaces joined
// by a hub in user space, which can lose, delay and cut off (partition) their traffic.
//
// Why a hub of our own: this machine's kernel has no netem qdisc ("Specified qdisc kind is
// unknown", and neither fq, etf, fq_codel nor cake), and nftables has no queue statement
// (nfnetlink_queue is missing), so neither the kernel nor a user-space NFQUEUE verdict can hold
// packets back. TAP devices work: every namespace gets one port `m0` (10.99.0.k/24, multicast
// routed through it) whose frames the hub reads and floods to the other ports — after a seeded
// loss draw, after the delay, and not from or to a host that is cut off. Everything stays inside
// the namespaces; nothing is added to the machine's own network. Needs root (CAP_NET_ADMIN).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace marc::launch {

struct NetFault {
  enum class Kind : std::uint8_t { kLoss, kDelay, kPartition };
  Kind kind = Kind::kLoss;
  double loss = 0;                        // kLoss: probability a frame is dropped, (0, 1]
  std::chrono::milliseconds delay{0};     // kDelay: one way, every frame
  std::string host;                       // kPartition: the host cut off
  std::chrono::milliseconds duration{0};  // kPartition: how long
  std::string text;                       // as given
};

// "loss 20%", "delay 50ms", "partition HOST 2s". Throws bus::ConfigError naming the valid forms.
NetFault parse_net_fault(const std::string& text);

class NetLab {
 public:
  static constexpr const char* kIface = "m0";

  // One namespace per host (and one for the observer: the process that calls enter()), each
  // with its port on the hub; namespaces left behind by a NetLab whose process is gone are
  // removed first. Throws std::runtime_error naming the command that failed.
  NetLab(const std::vector<std::string>& hosts, std::uint64_t seed);
  ~NetLab();  // stops the hub, removes the namespaces (and leaves the observer's)
  NetLab(const NetLab&) = delete;
  NetLab& operator=(const NetLab&) = delete;

  const std::string& netns(const std::string& host) const { return netns_.at(host); }
  // The calling thread moves into the observer's namespace: sockets and threads it creates
  // afterwards (DDS participants, children it forks) live there. leave() moves it back.
  void enter();
  void leave();

  void set_loss(double p);
  void set_delay(std::chrono::milliseconds d);
  void set_cut(const std::string& host, bool cut);

  struct Counters {
    std::uint64_t frames = 0;     // read from a port
    std::uint64_t delivered = 0;  // written to a port (a frame floods to every other port)
    std::uint64_t lost = 0;       // dropped by the loss draw
    std::uint64_t cut = 0;        // not delivered because its sender or receiver is cut off
    std::uint64_t delayed = 0;    // held back by the delay
    std::uint64_t overflow = 0;   // a full port or delay queue
  };
  Counters counters() const;

 private:
  struct Port;
  void run_hub();
  std::string prefix_;
  std::map<std::string, std::string> netns_;
  std::vector<std::unique_ptr<Port>> ports_;  // [0] = the observer's
  std::map<std::string, std::size_t> port_of_;
  std::uint64_t seed_;
  std::atomic<std::uint32_t> loss_ppm_{0};
  std::atomic<std::int64_t> delay_us_{0};
  std::atomic<bool> stop_{false};
  int home_ns_ = -1;  // the caller's namespace, for leave()
  mutable std::atomic<std::uint64_t> c_frames_{0}, c_delivered_{0}, c_lost_{0}, c_cut_{0}, c_delayed_{0},
      c_overflow_{0};
  std::thread hub_;
};

}  // namespace marc::launch
