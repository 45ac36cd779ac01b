// brains::Controller <-> control::Controller (agents_common::to_idl / from_idl): what the wire
// form keeps and what it drops (agents_common.hpp), and that the round trip runs the same
// policy bit for bit.
#include <gtest/gtest.h>

#include <cstring>
#include <limits>
#include <random>

#include "agents_common.hpp"
#include "marc/brains/control_agent.hpp"
#include "marc/types/types.hpp"

namespace marc {
namespace {

using agents_common::from_idl;
using agents_common::to_idl;

// A trained-looking controller: random weights of the size learned ones reach (|w| ~ 1, some
// larger), every field of the brains type set to a non-default value.
brains::Controller trained_like(std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> nd(0.0, 0.8);
  brains::Controller c;
  c.id = "7";
  c.weights.resize(brains::Controller::kWeightsPerAgent * brains::kNumControlAgents);
  for (double& w : c.weights) w = nd(gen);
  c.weights[3] = -2.75;
  c.weights[60] = 1e-300;  // exact doubles survive, not only "close" ones
  c.provenance.created_utc = "2026-01-02T03:04:05Z";
  c.provenance.parent_id = "3";
  c.provenance.fault_signature = {1, 2, 1, 1, 1, 1, 2};
  c.provenance.seed = 42;
  c.provenance.notes = "control.2";
  c.metrics.learning_episodes = 17;
  c.metrics.mse_v = 0.0123456789012345;
  c.metrics.mse_omega = 0.0456789;
  c.metrics.converged = true;
  return c;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

TEST(ControllerIdl, RoundTripReproducesTheActionsBitForBit) {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(seed);
    const brains::Controller c = trained_like(seed);
    const control::Controller wire = to_idl(c, 7);
    std::string why;
    EXPECT_TRUE(types::validate(wire, &why)) << why;  // a writer would send it
    const brains::Controller back = from_idl(wire);
    ASSERT_TRUE(same_bits(back.weights, c.weights));

    // The same actions on random states: a team (the trainer's view) and one ControlAgent per
    // wheel (what each control process loads).
    const brains::LearnerParams p;
    brains::AgentTeam a(p, 5), b(p, 6);
    brains::load_controller(c, a);
    brains::load_controller(back, b);
    std::array<brains::ControlAgent, brains::kNumControlAgents> single{
        brains::ControlAgent(0, p, 11), brains::ControlAgent(1, p, 12), brains::ControlAgent(2, p, 13),
        brains::ControlAgent(3, p, 14)};
    for (auto& s : single) brains::load_controller(back, s);
    std::mt19937_64 gen(100 + seed);
    std::uniform_real_distribution<double> v(-3.0, 3.0), w(-3.14, 3.14), ev(-2.0, 2.0), ew(-2.0, 2.0);
    int nonzero = 0;
    for (int t = 0; t < 500; ++t) {
      const double vx = v(gen), om = w(gen), e_v = ev(gen), e_w = ew(gen);
      std::array<double, brains::kNumControlAgents> xa{}, xb{};
      a.step(vx, om, e_v, e_w, false, xa);
      b.step(vx, om, e_v, e_w, false, xb);
      ASSERT_EQ(std::memcmp(xa.data(), xb.data(), sizeof(xa)), 0) << "state " << t;
      const brains::PolicyInput s = brains::normalize_state(vx, om, e_v, e_w, a.ranges);
      for (int k = 0; k < brains::kNumControlAgents; ++k) {
        const double ak = single[static_cast<std::size_t>(k)].step(s, 0.0, false);
        ASSERT_EQ(std::memcmp(&ak, &xa[static_cast<std::size_t>(k)], sizeof ak), 0) << "state " << t << " agent " << k;
        nonzero += ak != 0.0 ? 1 : 0;
      }
    }
    EXPECT_GT(nonzero, 1900);  // the policy acts: the comparison is not of zeros
  }
}

TEST(ControllerIdl, KeptFieldsAreEqualAndDroppedOnesAreAtTheirDefaults) {
  const brains::Controller c = trained_like(9);
  const control::Controller wire = to_idl(c, 7);
  EXPECT_EQ(wire.id(), 7u);
  EXPECT_EQ(std::string(wire.name()), "7");
  EXPECT_EQ(wire.parent_id(), 3u);
  EXPECT_EQ(wire.fault_signature(), 0b1000010);
  EXPECT_EQ(wire.origin(), control::ControllerOrigin::ORIGIN_LEARNED);
  EXPECT_EQ(std::string(wire.learned_by()), "control.2");
  const brains::Controller back = from_idl(wire);

  EXPECT_EQ(back.id, c.id);
  EXPECT_EQ(back.topology, c.topology);
  EXPECT_TRUE(same_bits(back.weights, c.weights));
  EXPECT_EQ(back.provenance.parent_id, c.provenance.parent_id);
  EXPECT_EQ(back.provenance.fault_signature, c.provenance.fault_signature);
  EXPECT_EQ(back.provenance.notes, c.provenance.notes);
  EXPECT_EQ(back.metrics.learning_episodes, c.metrics.learning_episodes);
  EXPECT_EQ(back.metrics.mse_v, c.metrics.mse_v);  // exact
  EXPECT_EQ(back.metrics.mse_omega, c.metrics.mse_omega);
  // Dropped: no IDL field (documented in agents_common.hpp).
  EXPECT_EQ(back.provenance.created_utc, "");
  EXPECT_EQ(back.provenance.seed, 0u);
  EXPECT_FALSE(back.metrics.converged);
  // ... and nothing else differs.
  brains::Controller expect = c;
  expect.provenance.created_utc.clear();
  expect.provenance.seed = 0;
  expect.metrics.converged = false;
  EXPECT_EQ(back, expect);

  // A "marc train" controller travels as ORIGIN_FILE.
  brains::Controller file = c;
  file.provenance.notes = "marc train marc-train-seed1";
  EXPECT_EQ(to_idl(file, 1).origin(), control::ControllerOrigin::ORIGIN_FILE);
  // Notes longer than learned_by (32) keep their first 32 characters.
  file.provenance.notes = std::string(40, 'n');
  EXPECT_EQ(from_idl(to_idl(file, 1)).provenance.notes, std::string(32, 'n'));
}

TEST(ControllerIdl, FaultSignaturesKeepWhichEntriesAreFaulty) {
  using FS = brains::FaultSignature;
  // Vectors of 1 and 2 (the monitor's first fault category, the planner's latched sensor)
  // come back exactly.
  for (const FS& f : {brains::kNoFaults, FS{2, 1, 1, 1, 1, 1, 1}, FS{1, 1, 1, 1, 2, 2, 2}, FS{2, 2, 2, 2, 2, 2, 2}}) {
    EXPECT_EQ(agents_common::signature_of(agents_common::signature_bits(f)), f);
  }
  // Higher categories and -1 (network full) are faults too: the bit is set, they come back as
  // 2, never as 1 (no fault) and never as 0 (a value the monitor does not produce).
  const FS raw{3, 1, -1, 1, 7, 1, 16};
  EXPECT_EQ(agents_common::signature_bits(raw), 0b1010101);
  EXPECT_EQ(agents_common::signature_of(agents_common::signature_bits(raw)), (FS{2, 1, 2, 1, 2, 1, 2}));
  for (unsigned bits = 0; bits < 128; ++bits) {
    EXPECT_EQ(agents_common::signature_bits(agents_common::signature_of(static_cast<std::uint8_t>(bits))), bits);
  }
}

TEST(ControllerIdl, AParentIdThatIsNotAnMsIdGoesAsNone) {
  brains::Controller c = trained_like(4);
  for (const std::string parent :
       {"marc-train-seed1", "-1", "12a", " 12", "+5", "4294967296", "99999999999999999999"}) {
    SCOPED_TRACE(parent);
    c.provenance.parent_id = parent;
    control::Controller wire;
    ASSERT_NO_THROW(wire = to_idl(c, 7));
    EXPECT_EQ(wire.parent_id(), 0u);
    const brains::Controller back = from_idl(wire);
    EXPECT_EQ(back.provenance.parent_id, "");
    EXPECT_TRUE(same_bits(back.weights, c.weights));  // the rest is unaffected
    EXPECT_EQ(back.provenance.notes, c.provenance.notes);
  }
  c.provenance.parent_id = "";
  EXPECT_EQ(to_idl(c, 7).parent_id(), 0u);
  c.provenance.parent_id = "4294967295";
  EXPECT_EQ(to_idl(c, 7).parent_id(), 4294967295u);
  EXPECT_EQ(from_idl(to_idl(c, 7)).provenance.parent_id, "4294967295");
  EXPECT_EQ(agents_common::wire_id("0"), 0u);
  EXPECT_EQ(agents_common::wire_id("15"), 15u);
  EXPECT_FALSE(agents_common::wire_id("").has_value());
  EXPECT_FALSE(agents_common::wire_id("1.5").has_value());
}

TEST(ControllerIdl, FromIdlRefusesAnotherTopologyNamingIt) {
  const control::Controller good = to_idl(trained_like(5), 12);
  const auto refused = [](const control::Controller& w) -> std::string {
    try {
      (void)from_idl(w);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "accepted";
  };
  control::Controller w = good;
  w.hidden(8);
  EXPECT_EQ(refused(w), "controller 12: topology 5-8-4 with 100 weights does not fit this build (5-4-4, 100 weights)");
  w = good;
  w.inputs(4);
  EXPECT_EQ(refused(w), "controller 12: topology 4-4-4 with 100 weights does not fit this build (5-4-4, 100 weights)");
  w = good;
  w.outputs(2);
  EXPECT_EQ(refused(w), "controller 12: topology 5-4-2 with 100 weights does not fit this build (5-4-4, 100 weights)");
  w = good;
  w.weights(std::vector<double>(101, 0.5));
  EXPECT_EQ(refused(w), "controller 12: topology 5-4-4 with 101 weights does not fit this build (5-4-4, 100 weights)");
  EXPECT_EQ(refused(good), "accepted");
}

}  // namespace
}  // namespace marc
