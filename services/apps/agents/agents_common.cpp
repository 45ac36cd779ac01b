#include "agents_common.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

namespace marc::agents_common {

std::uint8_t signature_bits(const brains::FaultSignature& f) {
  std::uint8_t b = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (f[i] != 1) b |= static_cast<std::uint8_t>(1u << i);
  }
  return b;
}

brains::FaultSignature signature_of(std::uint8_t bits) {
  brains::FaultSignature f = brains::kNoFaults;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if ((bits >> i) & 1u) f[i] = kWireFaultValue;
  }
  return f;
}

std::optional<std::uint32_t> wire_id(std::string_view id) {
  std::uint32_t v = 0;
  const char* const end = id.data() + id.size();
  const auto [ptr, ec] = std::from_chars(id.data(), end, v);
  if (id.empty() || ec != std::errc{} || ptr != end) return std::nullopt;
  return v;
}

control::Controller to_idl(const brains::Controller& c, std::uint32_t id) {
  control::Controller o;
  o.id(id);
  o.name(c.id.substr(0, 64));
  o.inputs(static_cast<std::uint8_t>(c.topology.inputs));
  o.hidden(static_cast<std::uint8_t>(c.topology.hidden));
  o.outputs(static_cast<std::uint8_t>(c.topology.outputs));
  o.weights(c.weights);
  o.origin(c.provenance.notes.find("marc train") != std::string::npos ? control::ControllerOrigin::ORIGIN_FILE
                                                                      : control::ControllerOrigin::ORIGIN_LEARNED);
  o.parent_id(wire_id(c.provenance.parent_id).value_or(0u));  // "" or not an M_s id: 0 = none
  o.fault_signature(signature_bits(c.provenance.fault_signature));
  o.mse_v(c.metrics.mse_v);
  o.mse_omega(c.metrics.mse_omega);
  o.episodes(static_cast<std::uint32_t>(c.metrics.learning_episodes));
  o.learned_by(c.provenance.notes.substr(0, 32));
  return o;
}

brains::Controller from_idl(const control::Controller& c) {
  brains::Controller o;
  o.id = std::to_string(c.id());
  o.topology.inputs = c.inputs();
  o.topology.hidden = c.hidden();
  o.topology.outputs = c.outputs();
  const brains::ControllerTopology expect{};
  if (o.topology.inputs != expect.inputs || o.topology.hidden != expect.hidden ||
      o.topology.outputs != expect.outputs ||
      c.weights().size() != brains::Controller::kWeightsPerAgent * brains::kNumControlAgents) {
    throw std::invalid_argument("controller " + std::to_string(c.id()) + ": topology " + std::to_string(c.inputs()) +
                                "-" + std::to_string(c.hidden()) + "-" + std::to_string(c.outputs()) + " with " +
                                std::to_string(c.weights().size()) +
                                " weights does not fit this build (5-4-4, 100 weights)");
  }
  o.weights = c.weights();
  o.provenance.fault_signature = signature_of(c.fault_signature());
  o.provenance.parent_id = c.parent_id() ? std::to_string(c.parent_id()) : "";
  o.provenance.notes = std::string(c.learned_by());
  o.metrics.mse_v = c.mse_v();
  o.metrics.mse_omega = c.mse_omega();
  o.metrics.learning_episodes = static_cast<int>(c.episodes());
  return o;
}

brains::Controller assemble_parts(const std::array<control::Controller, brains::kNumControlAgents>& parts,
                                  double tolerance) {
  auto close = [tolerance](double a, double b) {
    return std::abs(a - b) <= tolerance * std::max({1.0, std::abs(a), std::abs(b)});
  };
  const control::Controller& p0 = parts[0];
  brains::Controller out = from_idl(p0);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const control::Controller& p = parts[k];
    const std::string who = "part " + std::to_string(k + 1) + " (" + std::string(p.learned_by()) + ")";
    if (p.part() != k + 1) throw std::invalid_argument(who + " says it is part " + std::to_string(p.part()));
    if (p.session() != p0.session()) {
      throw std::invalid_argument(who + " is of session " + std::to_string(p.session()) + ", part 1 of " +
                                  std::to_string(p0.session()));
    }
    const brains::Controller c = from_idl(p);  // checks the topology
    if (p.episodes() != p0.episodes() || !close(p.mse_v(), p0.mse_v()) || !close(p.mse_omega(), p0.mse_omega())) {
      throw std::invalid_argument(who + " saw " + std::to_string(p.episodes()) + " learning episodes, test MSE v " +
                                  std::to_string(p.mse_v()) + " omega " + std::to_string(p.mse_omega()) +
                                  "; part 1 saw " + std::to_string(p0.episodes()) + ", " + std::to_string(p0.mse_v()) +
                                  ", " + std::to_string(p0.mse_omega()) + ": the agents did not run the same session");
    }
    const auto first = static_cast<long>(brains::Controller::kWeightsPerAgent * k);
    std::copy(c.weights.begin() + first,
              c.weights.begin() + first + static_cast<long>(brains::Controller::kWeightsPerAgent),
              out.weights.begin() + first);
  }
  out.provenance.notes = "learned online, session " + std::to_string(p0.session()) + " (4 agents)";
  out.metrics.converged = true;
  return out;
}

bool addressed_to(const agents::AgentCommand& c, const std::string& agent_id, common::Role role) {
  const std::string t(c.target());
  return t == agent_id || (t == "*" && c.target_role() == role);
}

int control_index(std::string_view id) {
  if (id.size() != 9 || id.substr(0, 8) != "control." || id[8] < '1' || id[8] > '4') return -1;
  return id[8] - '1';
}

void LearnedParts::new_order(std::uint64_t order_step) {
  order_step_ = order_step;
  parts_.clear();  // of earlier sessions
}

LearnedParts::Result LearnedParts::add(const control::Controller& c) {
  Result r;
  r.from = std::string(c.learned_by());
  if (c.stamp().step() < order_step_) {
    r.why = "stamped at step " + std::to_string(c.stamp().step()) + ", before the order of step " +
            std::to_string(order_step_);
    return r;
  }
  try {
    if (c.part() == 0) {
      r.controller = from_idl(c);
      r.kind = Kind::kComplete;
      return r;
    }
    if (c.part() > brains::kNumControlAgents) {
      r.why = "part " + std::to_string(c.part()) + " of a controller of " + std::to_string(brains::kNumControlAgents);
      return r;
    }
    if (control_index(r.from) != c.part() - 1) {
      r.why = "not control." + std::to_string(c.part());
      return r;
    }
    auto& parts = parts_[c.session()];
    parts[c.part() - 1u] = c;
    r.have = static_cast<int>(std::count_if(parts.begin(), parts.end(), [](const auto& p) { return p.has_value(); }));
    if (r.have < brains::kNumControlAgents) {
      r.kind = Kind::kWaiting;
      return r;
    }
    std::array<control::Controller, brains::kNumControlAgents> all;
    for (std::size_t k = 0; k < all.size(); ++k) all[k] = *parts[k];
    parts_.erase(c.session());
    r.from = "the 4 control agents, session " + std::to_string(c.session());
    r.controller = assemble_parts(all);
    r.kind = Kind::kComplete;
  } catch (const std::exception& e) {
    r.controller.reset();
    r.kind = Kind::kRefused;
    r.why = e.what();
  }
  return r;
}

}  // namespace marc::agents_common
