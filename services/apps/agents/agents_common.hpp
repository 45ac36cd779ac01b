// Shared by the agent processes (planner, monitor, control): controllers between the brains'
// value type and the IDL type, and the command inbox every agent runs.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>

#include "marc/brains/controller.hpp"
#include "marc/service/runtime.hpp"

namespace marc::agents_common {

// brains::Controller (id = decimal of the numeric IDL id) <-> control::Controller.
control::Controller to_idl(const brains::Controller& c, std::uint32_t id);
// Throws std::invalid_argument when the topology or weight count does not fit this build.
brains::Controller from_idl(const control::Controller& c);
// Fault vector entries != 1 as bits 0..6, and back (entries of set bits become 0).
std::uint8_t signature_bits(const brains::FaultSignature& f);
brains::FaultSignature signature_of(std::uint8_t bits);

// The 4 control agents' parts of one learning session (control::Controller.part = k, only block
// k meant) assembled into one controller: block k from part k, episodes and test MSEs must agree
// (every agent computes them from the same estimate + reference stream; in lockstep they are
// equal bit for bit, `tolerance` is relative). Throws std::invalid_argument saying which parts
// disagree or are malformed.
brains::Controller assemble_parts(const std::array<control::Controller, brains::kNumControlAgents>& parts,
                                  double tolerance = 1e-9);

// Does a command address this agent? target "*" with the agent's role, or its id.
bool addressed_to(const agents::AgentCommand& c, const std::string& agent_id, common::Role role);

// Commands are applied once, in order per issuer; the ack is the highest seq applied.
class CommandInbox {
 public:
  // True when `c` is new (not applied before); records it.
  bool accept(const agents::AgentCommand& c) {
    auto& last = last_[std::string(c.issuer())];
    if (c.seq() <= last) return false;
    last = c.seq();
    max_ = std::max(max_, c.seq());
    return true;
  }
  std::uint64_t ack() const { return max_; }

 private:
  std::map<std::string, std::uint64_t> last_;
  std::uint64_t max_ = 0;
};

}  // namespace marc::agents_common
