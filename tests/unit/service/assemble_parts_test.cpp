// The planner's assembly of the 4 control agents' learned parts into one controller.
#include <gtest/gtest.h>

#include "agents_common.hpp"

namespace marc {
namespace {

std::array<control::Controller, 4> parts() {
  std::array<control::Controller, 4> p;
  for (std::size_t k = 0; k < 4; ++k) {
    brains::Controller c;
    c.weights.assign(100, -1.0);  // the other agents' blocks: not meant
    for (std::size_t i = 0; i < 25; ++i)
      c.weights[25 * k + i] = static_cast<double>(k + 1) + 0.01 * static_cast<double>(i);
    c.provenance.parent_id = "1";
    c.metrics.learning_episodes = 6;
    c.metrics.mse_v = 0.0123;
    c.metrics.mse_omega = 0.0456;
    p[k] = agents_common::to_idl(c, 0);
    p[k].part(static_cast<std::uint8_t>(k + 1));
    p[k].session(2);
    p[k].learned_by("control." + std::to_string(k + 1));
  }
  return p;
}

TEST(AssembleParts, BlockKComesFromPartK) {
  const brains::Controller c = agents_common::assemble_parts(parts());
  ASSERT_EQ(c.weights.size(), 100u);
  for (std::size_t k = 0; k < 4; ++k) {
    for (std::size_t i = 0; i < 25; ++i) {
      EXPECT_EQ(c.weights[25 * k + i], static_cast<double>(k + 1) + 0.01 * static_cast<double>(i)) << k << " " << i;
    }
  }
  EXPECT_EQ(c.metrics.learning_episodes, 6);
  EXPECT_EQ(c.provenance.parent_id, "1");
  EXPECT_TRUE(c.metrics.converged);
}

TEST(AssembleParts, AgentsThatSawADifferentSessionAreRefused) {
  auto p = parts();
  p[2].mse_v(0.0124);
  try {
    (void)agents_common::assemble_parts(p);
    FAIL() << "accepted disagreeing parts";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("part 3 (control.3)"), std::string::npos) << e.what();
  }
  p = parts();
  p[1].episodes(5);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[3].session(3);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[0].part(2);
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
  p = parts();
  p[1].weights(std::vector<double>(99, 0.0));
  EXPECT_THROW((void)agents_common::assemble_parts(p), std::invalid_argument);
}

}  // namespace
}  // namespace marc
