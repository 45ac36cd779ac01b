#include "marc/brains/controller.hpp"

#include <cmath>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace marc::brains {

namespace {
void check_topology(const Controller& c) {
  const ControllerTopology expected;
  if (c.topology != expected || c.weights.size() != Controller::kWeightsPerAgent * kNumControlAgents) {
    throw std::invalid_argument("controller '" + c.id + "': topology " + std::to_string(c.topology.inputs) + "-" +
                                std::to_string(c.topology.hidden) + "-" + std::to_string(c.topology.outputs) + " (" +
                                c.topology.hidden_layout + ") with " + std::to_string(c.weights.size()) +
                                " weights does not match 5-4-4 per_agent with 100 weights");
  }
  // Every weight finite and within the stated bound: a controller of 1e300 weights (a forged
  // one, or a file edited by hand) saturates every unit and drives full torque (issue 23 §2).
  for (std::size_t i = 0; i < c.weights.size(); ++i) {
    if (!(std::abs(c.weights[i]) <= kMaxControllerWeight)) {
      throw std::invalid_argument("controller '" + c.id + "': weight " + std::to_string(i) + " (agent " +
                                  std::to_string(i / Controller::kWeightsPerAgent + 1) + ") is " +
                                  std::to_string(c.weights[i]) + ": every weight must be finite within +-" +
                                  std::to_string(static_cast<int>(kMaxControllerWeight)) +
                                  " (learned ones stay within +-3); learn it again or restore the file");
    }
  }
}
}  // namespace

AgentNetwork::Weights agent_weights(const Controller& c, int k) {
  check_topology(c);
  AgentNetwork::Weights w;
  for (std::size_t i = 0; i < Controller::kWeightsPerAgent; ++i) {
    w(static_cast<Eigen::Index>(i)) = c.weights[static_cast<std::size_t>(k) * Controller::kWeightsPerAgent + i];
  }
  return w;
}

Controller export_controller(const AgentTeam& team, std::string id) {
  Controller c;
  c.id = std::move(id);
  c.weights.reserve(Controller::kWeightsPerAgent * kNumControlAgents);
  for (int k = 0; k < kNumControlAgents; ++k) {
    const auto w = team.agent(k).network().weights();
    c.weights.insert(c.weights.end(), w.data(), w.data() + w.size());
  }
  return c;
}

void load_controller(const Controller& c, ControlAgent& agent) {
  agent.network().set_weights(agent_weights(c, agent.index()));
  agent.reset_episode();
}

void load_controller(const Controller& c, AgentTeam& team) {
  for (int k = 0; k < kNumControlAgents; ++k) load_controller(c, team.agent(k));
}

std::string to_json(const Controller& c) {
  nlohmann::json j;
  j["id"] = c.id;
  j["topology"] = {{"inputs", c.topology.inputs},
                   {"hidden", c.topology.hidden},
                   {"outputs", c.topology.outputs},
                   {"hidden_layout", c.topology.hidden_layout}};
  j["weights"] = c.weights;
  j["provenance"] = {{"created_utc", c.provenance.created_utc},
                     {"parent_id", c.provenance.parent_id},
                     {"fault_signature", c.provenance.fault_signature},
                     {"seed", c.provenance.seed},
                     {"notes", c.provenance.notes}};
  j["metrics"] = {{"learning_episodes", c.metrics.learning_episodes},
                  {"mse_v", c.metrics.mse_v},
                  {"mse_omega", c.metrics.mse_omega},
                  {"converged", c.metrics.converged}};
  return j.dump(2);
}

Controller controller_from_json(std::string_view text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("controller JSON: parse error: ") + e.what());
  }
  auto need = [](const nlohmann::json& o, const char* key) -> const nlohmann::json& {
    if (!o.is_object() || !o.contains(key)) {
      throw std::runtime_error(std::string("controller JSON: missing key '") + key + "'");
    }
    return o.at(key);
  };
  Controller c;
  try {
    c.id = need(j, "id").get<std::string>();
    const auto& t = need(j, "topology");
    c.topology.inputs = need(t, "inputs").get<int>();
    c.topology.hidden = need(t, "hidden").get<int>();
    c.topology.outputs = need(t, "outputs").get<int>();
    c.topology.hidden_layout = need(t, "hidden_layout").get<std::string>();
    c.weights = need(j, "weights").get<std::vector<double>>();
    const auto& p = need(j, "provenance");
    c.provenance.created_utc = need(p, "created_utc").get<std::string>();
    c.provenance.parent_id = need(p, "parent_id").get<std::string>();
    c.provenance.fault_signature = need(p, "fault_signature").get<FaultSignature>();
    c.provenance.seed = need(p, "seed").get<std::uint64_t>();
    c.provenance.notes = need(p, "notes").get<std::string>();
    const auto& m = need(j, "metrics");
    c.metrics.learning_episodes = need(m, "learning_episodes").get<int>();
    c.metrics.mse_v = need(m, "mse_v").get<double>();
    c.metrics.mse_omega = need(m, "mse_omega").get<double>();
    c.metrics.converged = need(m, "converged").get<bool>();
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("controller JSON: bad value: ") + e.what());
  }
  check_topology(c);
  return c;
}

void save_controller(const Controller& c, const std::filesystem::path& file) {
  const std::filesystem::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write controller file " + tmp.string());
    out << to_json(c) << '\n';
    if (!out.flush()) throw std::runtime_error("cannot write controller file " + tmp.string());
  }
  std::filesystem::rename(tmp, file);  // atomic replace
}

Controller load_controller_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error("cannot open controller file " + file.string());
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return controller_from_json(ss.str());
  } catch (const std::exception& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
}

}  // namespace marc::brains
