#include "asyncrl/env/bench.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

#include "asyncrl/env/env.h"

namespace asyncrl::env {
namespace {

TEST(EnvBenchmark, OneLinePerRegisteredEnvAndTheRenderCase) {
  std::ostringstream out;
  RunEnvBenchmark(out, 0.01);
  std::istringstream lines(out.str());
  std::string line;
  std::getline(lines, line);  // the title
  for (const std::string& id : RegisteredIds()) {
    ASSERT_TRUE(std::getline(lines, line));
    EXPECT_EQ(line.rfind(id + " ", 0), 0u) << line;
    EXPECT_NE(line.find(" steps/s"), std::string::npos) << line;
    EXPECT_NE(line.find(" steps/cpu-s"), std::string::npos) << line;
    // the per-CPU-second ratio to CartPole-v1 of the same run (CartPole itself: 1)
    if (id == "CartPole-v1") {
      EXPECT_NE(line.find("  1.000x CartPole-v1"), std::string::npos) << line;
    }
    EXPECT_NE(line.find("x CartPole-v1"), std::string::npos) << line;
  }
  ASSERT_TRUE(std::getline(lines, line));
  EXPECT_EQ(line.rfind("LunarLander-v3 + Render()", 0), 0u) << line;
  // with $ALE_ROMS_DIR: each Atari game once more through the pixel pipeline
  for (const std::string& id : RegisteredIds()) {
    if (id.rfind("ALE/", 0) != 0) continue;
    ASSERT_TRUE(std::getline(lines, line));
    EXPECT_EQ(line.rfind(id + " pixels", 0), 0u) << line;
  }
  EXPECT_FALSE(std::getline(lines, line)) << "unexpected line: " << line;
}

}  // namespace
}  // namespace asyncrl::env
