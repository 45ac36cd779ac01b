// Shared by the agent processes (planner, monitor, control): controllers between the brains'
// value type and the IDL type, and the command inbox every agent runs.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "marc/brains/controller.hpp"
#include "marc/service/runtime.hpp"

namespace marc::agents_common {

// brains::Controller <-> control::Controller (idl/control.idl). from_idl(to_idl(c, id)) gives
// the same weights bit for bit (so the same actions) and keeps:
//   id               -> the key `id` (the caller's number); back: its decimal ("7"). The
//                       brains id text also goes to `name` (first 64 characters, not read back).
//   topology         -> inputs / hidden / outputs; back: checked against this build (5-4-4,
//                       100 weights), hidden_layout is the only one there is ("per_agent").
//   weights          -> weights, exact.
//   parent_id        -> the number when it is an M_s id (wire_id()); anything else (a file
//                       name, "-1", "12a", > 2^32 - 1) goes as 0 = none, and comes back "".
//                       Never throws: a controller file may name any parent.
//   fault_signature  -> 7 bits, bit i = entry i != 1 (a fault: a FuzzyART category >= 2, or -1
//                       = network full); back: 1 for a clear bit, kWireFaultValue (2) for a
//                       set one. Exact for all-1 vectors, for latched sensors (the planner
//                       writes 2) and for first fault categories (2); a category >= 3 or -1
//                       comes back as 2 (the IDL field is the bit mask, 0..127), so
//                       closest_controller() on a mirrored M_s counts such an entry as 1 off
//                       from the raw vector.
//   notes            -> learned_by (first 32 characters); origin is ORIGIN_FILE when the notes
//                       name "marc train", else ORIGIN_LEARNED (not read back).
//   learning_episodes, mse_v, mse_omega -> episodes, mse_v, mse_omega, exact.
// Dropped (the IDL has no field; back at their defaults): provenance.created_utc (""),
// provenance.seed (0), metrics.converged (false; assemble_parts() sets it). Only a `marc train`
// file has the first two (the planner's M_s keeps the file's; its mirror on a standby and the
// control agents get them empty); nothing on the DDS side reads them.
inline constexpr int kWireFaultValue = 2;
control::Controller to_idl(const brains::Controller& c, std::uint32_t id);
// Throws std::invalid_argument when the topology or weight count does not fit this build:
// "controller <id>: topology <i>-<h>-<o> with <n> weights does not fit this build (5-4-4,
// 100 weights)".
brains::Controller from_idl(const control::Controller& c);
// Fault vector entries != 1 as bits 0..6, and back (entries of set bits become 2).
std::uint8_t signature_bits(const brains::FaultSignature& f);
brains::FaultSignature signature_of(std::uint8_t bits);
// A controller id as the IDL's uint32: plain decimal digits that fit, else nullopt (no sign,
// no spaces, not empty).
std::optional<std::uint32_t> wire_id(std::string_view id);

// The 4 control agents' parts of one learning session (control::Controller.part = k, only block
// k meant) assembled into one controller: block k from part k, episodes and test MSEs must agree
// (every agent computes them from the same estimate + reference stream; in lockstep they are
// equal bit for bit, `tolerance` is relative). Throws std::invalid_argument saying which parts
// disagree or are malformed.
brains::Controller assemble_parts(const std::array<control::Controller, brains::kNumControlAgents>& parts,
                                  double tolerance = 1e-9);

// "control.k" (k = 1..4) -> k - 1; anything else -> -1.
int control_index(std::string_view agent_id);

// The planner's collection of a learning session's result (issue 17 item 2: a DDS-free unit).
// A control agent publishes its part k of session s (control::Controller.part = k, only block k
// meant); a part 0 is a whole controller. Parts stamped before the learning order in force are
// of an earlier session (the learned topic keeps its history: a restarted planner gets them too)
// and ignored; so is part k from anyone but control.k (a hot standby learns alongside and
// publishes one too). The fourth part of a session assembles it (assemble_parts) and drops its
// parts; a new order drops every part.
class LearnedParts {
 public:
  enum class Kind {
    kIgnored,   // stale, or not from the part's own agent: `why`
    kWaiting,   // kept: `have` of 4 for this session
    kComplete,  // `controller` (from `from`)
    kRefused,   // the session's parts (or a whole controller) do not make one: `why`
  };
  struct Result {
    Kind kind = Kind::kIgnored;
    std::string why;
    std::string from;  // "the 4 control agents, session s" or the whole controller's publisher
    int have = 0;
    std::optional<brains::Controller> controller;
  };
  // The learning order in force was given at `order_step`.
  void new_order(std::uint64_t order_step);
  std::uint64_t order_step() const { return order_step_; }
  Result add(const control::Controller& c);
  std::size_t sessions_pending() const { return parts_.size(); }

 private:
  std::uint64_t order_step_ = 0;
  std::map<std::uint32_t, std::array<std::optional<control::Controller>, brains::kNumControlAgents>> parts_;
};

// Does a command address this agent? target "*" with the agent's role, or its id.
bool addressed_to(const agents::AgentCommand& c, const std::string& agent_id, common::Role role);

// A counter from the network that must only grow by small steps (a controller's or a
// configuration's version, a fault vector's window): `next` follows `last` when it is not older
// and at most `max_jump` ahead; anything follows nothing. One forged sample with 2^32-1 would
// otherwise latch it: every real later one looks old (issue 23 §2).
inline bool plausible_successor(std::optional<std::uint64_t> last, std::uint64_t next, std::uint64_t max_jump) {
  return !last || (next >= *last && next - *last <= max_jump);
}
inline constexpr std::uint64_t kMaxVersionJump = 1000;  // a planner makes a few per mission
inline constexpr std::uint64_t kMaxWindowJump = 64;     // 64 monitor windows: 41 s of steps

// Commands are applied once, in order per issuer; the ack is the highest seq applied. Sequence
// numbers are clocks (the planner's microseconds since the epoch at its start, + 1 per command;
// marc operator's milliseconds): one more than an hour ahead of this host's clock in
// microseconds cannot be real and is refused and counted — accepted, seq 2^64-1 made every
// later real command look old, and acknowledged all of them (issue 23 §2).
class CommandInbox {
 public:
  static constexpr std::uint64_t kMaxClockLeadUs = 3'600'000'000ull;  // 1 h: clock skew between hosts
  // True when `c` is new (not applied before) and plausible; records it.
  bool accept(const agents::AgentCommand& c,
              std::chrono::system_clock::time_point now = std::chrono::system_clock::now()) {
    const auto now_us = static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count());
    if (c.seq() > now_us + kMaxClockLeadUs) {
      ++refused_;
      return false;
    }
    const std::string issuer(c.issuer());
    auto& last = last_[issuer];
    if (c.seq() <= last) return false;
    last = c.seq();
    max_ = std::max(max_, c.seq());
    order_.erase(std::remove(order_.begin(), order_.end(), issuer), order_.end());
    order_.push_back(issuer);
    if (order_.size() > 16) order_.erase(order_.begin());
    ++accepted_;
    return true;
  }
  std::uint64_t ack() const { return max_; }
  // The last seq applied per issuer, the `n` issuers heard from most recently (AgentStatus.acks):
  // a planner's command is acknowledged by the planner's own entry, never by a higher seq of
  // another issuer (a hot standby, an operator).
  std::vector<std::pair<std::string, std::uint64_t>> acks(std::size_t n = 4) const {
    std::vector<std::pair<std::string, std::uint64_t>> out;
    for (auto it = order_.rbegin(); it != order_.rend() && out.size() < n; ++it) out.emplace_back(*it, last_.at(*it));
    return out;
  }
  std::uint64_t refused() const { return refused_; }  // implausible seqs (not duplicates)
  std::uint64_t accepted() const { return accepted_; }

 private:
  std::uint64_t accepted_ = 0;
  std::map<std::string, std::uint64_t> last_;
  std::vector<std::string> order_;  // issuers, the most recently heard last
  std::uint64_t max_ = 0;
  std::uint64_t refused_ = 0;
};

// The inbox's acks into the status: the highest seq, and per issuer when a command was
// accepted since `reported` (a pass that took none allocates nothing).
inline void report_acks(service::StatusReporter& status, const CommandInbox& inbox, std::uint64_t& reported) {
  status.set_ack(inbox.ack());
  if (inbox.accepted() == reported) return;
  reported = inbox.accepted();
  status.set_acks(inbox.acks());
}

}  // namespace marc::agents_common
