#include <gtest/gtest.h>

#include <limits>

#include "asyncrl/env/env.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

TEST(Space, Discrete) {
  const Space s = Space::Discrete(3);
  EXPECT_TRUE(s.discrete());
  EXPECT_EQ(s.n, 3);
  EXPECT_EQ(s.Size(), 1);
  EXPECT_EQ(s.ToString(), "Discrete(3)");
  EXPECT_THROW(Space::Discrete(0), InputError);
}

TEST(Space, Box) {
  const Space s = Space::Box({4}, {-1, -kInf, -2, -3}, {1, kInf, 2, 3});
  EXPECT_FALSE(s.discrete());
  EXPECT_EQ(s.Size(), 4);
  EXPECT_EQ(s.ToString(), "Box(4)");
  const Space img =
      Space::Box({4, 84, 84}, std::vector<float>(4 * 84 * 84, 0.0f), std::vector<float>(4 * 84 * 84, 255.0f));
  EXPECT_EQ(img.Size(), 4 * 84 * 84);
  EXPECT_EQ(img.ToString(), "Box(4x84x84)");
}

TEST(Space, BoxRejectsBadBounds) {
  EXPECT_THROW(Space::Box({2}, {0}, {1, 1}), InputError);
  EXPECT_THROW(Space::Box({2}, {0, 2}, {1, 1}), InputError);  // low > high
  EXPECT_THROW(Space::Box({0}, {}, {}), InputError);
  EXPECT_THROW(Space::Box({1}, {std::numeric_limits<float>::quiet_NaN()}, {1}), InputError);
}

TEST(Space, Contains) {
  const Space box = Space::Box({2}, {-1, -kInf}, {1, kInf});
  const float in[] = {0.5f, 1e30f};
  const float edge[] = {1.0f, -1e30f};
  const float out[] = {1.5f, 0.0f};
  const float nan[] = {std::numeric_limits<float>::quiet_NaN(), 0.0f};
  const float short_x[] = {0.0f};
  EXPECT_TRUE(box.Contains(in));
  EXPECT_TRUE(box.Contains(edge));
  EXPECT_FALSE(box.Contains(out));
  EXPECT_FALSE(box.Contains(nan));
  EXPECT_FALSE(box.Contains(short_x));

  const Space d = Space::Discrete(2);
  const float one[] = {1.0f};
  const float two[] = {2.0f};
  const float half[] = {0.5f};
  EXPECT_TRUE(d.Contains(one));
  EXPECT_FALSE(d.Contains(two));
  EXPECT_FALSE(d.Contains(half));
}

}  // namespace
}  // namespace asyncrl::env
