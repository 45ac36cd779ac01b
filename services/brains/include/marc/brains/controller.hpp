// A learned controller c_i of the solution memory M_s: the weights of the 4 agents' networks
// plus where it came from and how good it was. Value type; JSON file I/O. Loading a saved
// controller reproduces the agents' actions bit for bit (doubles are written round-trip exact).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "marc/brains/control_agent.hpp"

namespace marc::brains {

// The monitor's fault vector {f_enc1..4, f_gps, f_ins, f_unc}; a controller is learned for one.
inline constexpr std::size_t kFaultVectorSize = 7;
using FaultSignature = std::array<int, kFaultVectorSize>;
inline constexpr FaultSignature kNoFaults{1, 1, 1, 1, 1, 1, 1};  // the default mode

struct ControllerTopology {
  int inputs = kPolicyInputs;  // incl. bias
  int hidden = kPolicyHidden;  // per agent
  int outputs = kNumControlAgents;
  std::string hidden_layout = "per_agent";  // each agent owns a 5-4-1 net
  friend bool operator==(const ControllerTopology&, const ControllerTopology&) = default;
};

struct ControllerProvenance {
  std::string created_utc;                     // ISO 8601
  std::string parent_id;                       // controller learning started from ("" = none)
  FaultSignature fault_signature = kNoFaults;  // fault vector it was learned for
  std::uint64_t seed = 0;
  std::string notes;
  friend bool operator==(const ControllerProvenance&, const ControllerProvenance&) = default;
};

struct ControllerMetrics {
  int learning_episodes = 0;
  double mse_v = 0.0;      // last test MSE (m/s)^2
  double mse_omega = 0.0;  // (rad/s)^2
  bool converged = false;
  friend bool operator==(const ControllerMetrics&, const ControllerMetrics&) = default;
};

// A weight past this is refused wherever a controller is loaded or read (learned controllers have
// stayed within +-2.2: seed 3's case-1 controller's largest is 2.13).
inline constexpr double kMaxControllerWeight = 100.0;

struct Controller {
  static constexpr std::size_t kWeightsPerAgent = AgentNetwork::kNumWeights;
  std::string id;
  ControllerTopology topology;
  std::vector<double> weights;  // agent-major: agent k at [25k, 25k + 25)
  ControllerProvenance provenance;
  ControllerMetrics metrics;
  friend bool operator==(const Controller&, const Controller&) = default;
};

// Weights of agent k (what control process k loads).
AgentNetwork::Weights agent_weights(const Controller& c, int k);
// Snapshot the 4 agents of a team / load a controller into them (throws std::invalid_argument
// on a topology mismatch).
Controller export_controller(const AgentTeam& team, std::string id);
void load_controller(const Controller& c, AgentTeam& team);
void load_controller(const Controller& c, ControlAgent& agent);

std::string to_json(const Controller& c);
// Throws std::runtime_error naming the missing / bad key.
Controller controller_from_json(std::string_view json);
void save_controller(const Controller& c, const std::filesystem::path& file);
Controller load_controller_file(const std::filesystem::path& file);

}  // namespace marc::brains
