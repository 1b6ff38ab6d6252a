#include "asyncrl/util/strings.h"

#include <gtest/gtest.h>

namespace asyncrl {
namespace {

TEST(Levenshtein, KnownDistances) {
  EXPECT_EQ(Levenshtein("kitten", "sitting"), 3u);
  EXPECT_EQ(Levenshtein("flaw", "lawn"), 2u);
  EXPECT_EQ(Levenshtein("", ""), 0u);
  EXPECT_EQ(Levenshtein("", "abc"), 3u);
  EXPECT_EQ(Levenshtein("abc", ""), 3u);
  EXPECT_EQ(Levenshtein("abc", "abc"), 0u);
  EXPECT_EQ(Levenshtein("abc", "acb"), 2u);  // a transposition is two edits
  EXPECT_EQ(Levenshtein("CartPol-v1", "CartPole-v1"), 1u);
  EXPECT_EQ(Levenshtein("a", "A"), 1u);  // case-sensitive
}

TEST(Levenshtein, Symmetric) {
  EXPECT_EQ(Levenshtein("saturday", "sunday"), 3u);
  EXPECT_EQ(Levenshtein("sunday", "saturday"), 3u);
}

TEST(NearestMatch, FindsMisspelling) {
  const std::vector<std::string> ids = {"CartPole-v1", "Acrobot-v1", "MountainCar-v0"};
  EXPECT_EQ(NearestMatch("CartPol-v1", ids), "CartPole-v1");
  EXPECT_EQ(NearestMatch("cartpole-v1", ids), "CartPole-v1");  // case ignored
  EXPECT_EQ(NearestMatch("Acrobot-v2", ids), "Acrobot-v1");
  EXPECT_EQ(NearestMatch("MountainCar", ids), "MountainCar-v0");
}

TEST(NearestMatch, NothingWhenFarOrEmpty) {
  const std::vector<std::string> ids = {"CartPole-v1", "Acrobot-v1"};
  EXPECT_EQ(NearestMatch("Pong-v5", ids), "");
  EXPECT_EQ(NearestMatch("anything", {}), "");
}

TEST(NearestMatch, TiesGoToEarlierCandidate) {
  EXPECT_EQ(NearestMatch("lr", {"lx", "ly"}), "lx");
  EXPECT_EQ(NearestMatch("lr", {"ly", "lx"}), "ly");
}

}  // namespace
}  // namespace asyncrl
