#include "asyncrl/replay/transition_replay.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <vector>

#include "asyncrl/util/error.h"

namespace asyncrl::replay {
namespace {

TransitionReplayOptions Scalar(int64_t capacity, int n_step, double gamma) {
  TransitionReplayOptions o;
  o.capacity = capacity;
  o.frame_size = 1;
  o.stack = 1;
  o.n_step = n_step;
  o.gamma = gamma;
  return o;
}

std::vector<float> One(float v) { return {v}; }

// A batch of one column holding entry j's transition.
TransitionBatch One(const TransitionReplay& r, int64_t j, int* steps = nullptr) {
  TransitionBatch b;
  b.obs.resize(r.obs_size(), 1);
  b.next_obs.resize(r.obs_size(), 1);
  b.actions.resize(1);
  b.returns.resize(1);
  b.discounts.resize(1);
  b.weights.resize(1);
  b.entries.resize(1);
  const int m = r.Transition(j, b, 0);
  if (steps != nullptr) *steps = m;
  return b;
}

TEST(TransitionReplay, WrapsAroundKeepingTheNewestEntries) {
  // capacity 6, one long episode: observation of entry j is j, reward of step j is 10 j
  TransitionReplay r(Scalar(6, 1, 0.9));
  r.BeginEpisode(One(0));
  for (int j = 0; j < 9; ++j) r.Add(j % 2, 10.0f * j, false, false, One(j + 1.0f));
  // entries 0..9 written; 4..9 kept; transitions 4..8 (9 has no next observation yet)
  EXPECT_EQ(r.written(), 10);
  EXPECT_EQ(r.sampleable(), 5);
  for (int64_t j = 0; j < 4; ++j) EXPECT_FALSE(r.Sampleable(j)) << j;
  for (int64_t j = 4; j < 9; ++j) {
    ASSERT_TRUE(r.Sampleable(j)) << j;
    const TransitionBatch b = One(r, j);
    EXPECT_EQ(b.obs(0, 0), static_cast<float>(j));
    EXPECT_EQ(b.next_obs(0, 0), static_cast<float>(j + 1));
    EXPECT_EQ(b.returns[0], 10.0f * j);
    EXPECT_FLOAT_EQ(b.discounts[0], 0.9f);
    EXPECT_EQ(b.actions[0], j % 2);
  }
  EXPECT_FALSE(r.Sampleable(9));
  // the sampler only ever returns kept transitions, each about equally often
  Rng rng(1);
  TransitionBatch batch;
  std::map<int64_t, int> counts;
  for (int k = 0; k < 2000; ++k) {
    r.SampleUniform(8, rng, batch);
    for (int64_t e : batch.entries) ++counts[e];
  }
  ASSERT_EQ(counts.size(), 5u);
  for (const auto& [e, c] : counts) {
    EXPECT_GE(e, 4);
    EXPECT_LE(e, 8);
    EXPECT_NEAR(c / 16000.0, 0.2, 0.02) << "entry " << e;  // 7 standard errors
  }
}

// An episode s0 -(1)-> s1 -(2)-> s2 -(4)-> s3, ended by `end` after the third step.
TransitionReplay ThreeSteps(bool terminated, int n, double gamma) {
  TransitionReplay r(Scalar(32, n, gamma));
  r.BeginEpisode(One(100));
  r.Add(0, 1.0f, false, false, One(101));
  r.Add(1, 2.0f, false, false, One(102));
  r.Add(0, 4.0f, terminated, !terminated, One(103));
  return r;
}

TEST(TransitionReplay, NStepReturnsStopAtATerminatedEnd) {
  const TransitionReplay r = ThreeSteps(true, 3, 0.5);
  EXPECT_FALSE(r.in_episode());
  EXPECT_EQ(r.sampleable(), 3);
  EXPECT_FALSE(r.Sampleable(3));  // the final observation is not a transition
  int m = 0;
  TransitionBatch b = One(r, 0, &m);
  EXPECT_EQ(m, 3);
  EXPECT_FLOAT_EQ(b.returns[0], 1.0f + 0.5f * 2.0f + 0.25f * 4.0f);  // 3
  EXPECT_EQ(b.discounts[0], 0.0f);                                   // no bootstrap
  b = One(r, 1, &m);
  EXPECT_EQ(m, 2);
  EXPECT_FLOAT_EQ(b.returns[0], 2.0f + 0.5f * 4.0f);  // 4
  EXPECT_EQ(b.discounts[0], 0.0f);
  b = One(r, 2, &m);
  EXPECT_EQ(m, 1);
  EXPECT_FLOAT_EQ(b.returns[0], 4.0f);
  EXPECT_EQ(b.discounts[0], 0.0f);
}

TEST(TransitionReplay, NStepReturnsBootstrapFromATruncatedEnd) {
  const TransitionReplay r = ThreeSteps(false, 3, 0.5);
  int m = 0;
  TransitionBatch b = One(r, 0, &m);
  EXPECT_EQ(m, 3);
  EXPECT_FLOAT_EQ(b.returns[0], 3.0f);
  EXPECT_FLOAT_EQ(b.discounts[0], 0.125f);  // gamma^3, from the final observation
  EXPECT_EQ(b.next_obs(0, 0), 103.0f);
  b = One(r, 1, &m);
  EXPECT_FLOAT_EQ(b.returns[0], 4.0f);
  EXPECT_FLOAT_EQ(b.discounts[0], 0.25f);
  EXPECT_EQ(b.next_obs(0, 0), 103.0f);
  b = One(r, 2, &m);
  EXPECT_FLOAT_EQ(b.discounts[0], 0.5f);
  EXPECT_EQ(b.obs(0, 0), 102.0f);
  EXPECT_EQ(b.next_obs(0, 0), 103.0f);
}

TEST(TransitionReplay, NStepTransitionsWaitForTheirStepsAndStayInTheirEpisode) {
  TransitionReplay r(Scalar(32, 2, 0.5));
  r.BeginEpisode(One(0));
  r.Add(0, 1.0f, false, false, One(1));
  EXPECT_FALSE(r.Sampleable(0));  // needs two steps
  r.Add(0, 2.0f, false, false, One(2));
  ASSERT_TRUE(r.Sampleable(0));
  EXPECT_FALSE(r.Sampleable(1));
  TransitionBatch b = One(r, 0);
  EXPECT_FLOAT_EQ(b.returns[0], 1.0f + 0.5f * 2.0f);
  EXPECT_FLOAT_EQ(b.discounts[0], 0.25f);
  EXPECT_EQ(b.next_obs(0, 0), 2.0f);
  r.Add(0, 8.0f, true, false, One(3));  // entries 0..3: the first episode
  r.BeginEpisode(One(10));              // entry 4
  r.Add(1, 16.0f, false, false, One(11));
  r.Add(1, 32.0f, false, false, One(12));
  // entry 2 (the last step of episode 1) does not reach into episode 2
  b = One(r, 2);
  EXPECT_FLOAT_EQ(b.returns[0], 8.0f);
  EXPECT_EQ(b.discounts[0], 0.0f);
  b = One(r, 4);
  EXPECT_FLOAT_EQ(b.returns[0], 16.0f + 0.5f * 32.0f);
  EXPECT_FLOAT_EQ(b.discounts[0], 0.25f);
  EXPECT_EQ(b.obs(0, 0), 10.0f);
  EXPECT_EQ(r.sampleable(), 4);  // 0, 1, 2 and 4
}

TEST(TransitionReplay, FrameStacksAreRebuiltFromFramesStoredOnce) {
  // stack 3 of 2-float frames; frame f of the episode is (f, -f); an observation is
  // [f-2, f-1, f] with frames before the episode start repeating the first one
  TransitionReplayOptions o = Scalar(8, 1, 0.9);
  o.frame_size = 2;
  o.stack = 3;
  TransitionReplay r(o);
  const auto stacked = [](int f) {
    std::vector<float> obs;
    for (int c = 2; c >= 0; --c) {
      const int g = std::max(f - c, 0);
      obs.push_back(static_cast<float>(g));
      obs.push_back(static_cast<float>(-g));
    }
    return obs;
  };
  r.BeginEpisode(stacked(0));
  for (int f = 1; f <= 5; ++f) r.Add(0, 1.0f, false, false, stacked(f));
  std::vector<float> out(6);
  for (int f = 0; f <= 5; ++f) {
    r.Observation(f, out);
    EXPECT_EQ(out, stacked(f)) << "frame " << f;
  }
  // 10 entries in a ring of 8: entries 2..9 kept, 4..8 sampleable (2 and 3 lack history)
  for (int f = 6; f <= 9; ++f) r.Add(0, 1.0f, false, false, stacked(f));
  EXPECT_FALSE(r.Sampleable(3));
  EXPECT_TRUE(r.Sampleable(4));
  EXPECT_EQ(r.sampleable(), 5);
  const TransitionBatch b = One(r, 4);
  std::vector<float> col(b.obs.data(), b.obs.data() + 6), next(b.next_obs.data(), b.next_obs.data() + 6);
  EXPECT_EQ(col, stacked(4));
  EXPECT_EQ(next, stacked(5));
}

TEST(TransitionReplay, QuantizedFramesComeBackBitForBit) {
  TransitionReplayOptions o = Scalar(300, 1, 0.9);
  o.frame_size = 256;
  o.quantized = true;
  TransitionReplay r(o);
  std::vector<float> frame(256);
  for (int k = 0; k < 256; ++k) frame[k] = static_cast<float>(k) / 255.0f;  // as env::FrameToObs
  r.BeginEpisode(frame);
  std::vector<float> out(256);
  r.Observation(0, out);
  EXPECT_EQ(out, frame);
}

TEST(TransitionReplay, PrioritiesAndImportanceWeights) {
  TransitionReplayOptions o = Scalar(16, 1, 0.9);
  o.prioritized = true;
  o.alpha = 1.0;
  TransitionReplay r(o);
  r.BeginEpisode(One(0));
  r.Add(0, 0.0f, false, false, One(1));
  r.Add(0, 0.0f, false, false, One(2));
  r.Add(0, 0.0f, true, false, One(3));
  // new transitions enter with the largest priority so far (1 at the start)
  EXPECT_EQ(r.Priority(0), 1.0);
  EXPECT_EQ(r.Priority(2), 1.0);
  EXPECT_EQ(r.Priority(3), 0.0);  // the final entry
  const std::vector<int64_t> entries = {0, 1, 2};
  const std::vector<float> td = {-0.5f, 1.5f, 3.0f};
  r.UpdatePriorities(entries, td, 0.5);  // p = |td| + 0.5 (alpha 1): 1, 2, 3.5
  EXPECT_DOUBLE_EQ(r.Priority(0), 1.0);
  EXPECT_DOUBLE_EQ(r.Priority(1), 2.0);
  EXPECT_DOUBLE_EQ(r.Priority(2), 3.5);
  EXPECT_DOUBLE_EQ(r.max_priority(), 3.5);
  // P = 1/6.5, 2/6.5, 3.5/6.5; w = (3 P)^-beta / max over the batch
  const double beta = 0.5;
  const double p[3] = {1.0 / 6.5, 2.0 / 6.5, 3.5 / 6.5};
  Rng rng(9);
  TransitionBatch b;
  std::vector<int> counts(3, 0);
  const int rounds = 20000;
  for (int k = 0; k < rounds; ++k) {
    r.SamplePrioritized(4, beta, rng, b);
    double max_w = 0.0;
    for (int i = 0; i < 4; ++i) max_w = std::max(max_w, std::pow(3.0 * p[b.entries[i]], -beta));
    for (int i = 0; i < 4; ++i) {
      ++counts[b.entries[i]];
      EXPECT_NEAR(b.weights[i], std::pow(3.0 * p[b.entries[i]], -beta) / max_w, 1e-6);
    }
  }
  for (int e = 0; e < 3; ++e) {
    // stratified sampling has less variance than independent draws: the binomial bound holds
    EXPECT_NEAR(counts[e] / (4.0 * rounds), p[e], 5.0 * std::sqrt(p[e] * (1 - p[e]) / (4.0 * rounds))) << e;
  }
  // a new transition now enters with priority 3.5
  r.BeginEpisode(One(10));
  r.Add(0, 0.0f, true, false, One(11));
  EXPECT_DOUBLE_EQ(r.Priority(4), 3.5);
}

TEST(TransitionReplay, OverwrittenTransitionsLeaveTheSumTree) {
  TransitionReplayOptions o = Scalar(4, 1, 0.9);
  o.prioritized = true;
  TransitionReplay r(o);
  r.BeginEpisode(One(0));
  for (int j = 0; j < 7; ++j) r.Add(0, 0.0f, false, false, One(j + 1.0f));
  // entries 4..7 kept; transitions 4, 5, 6
  EXPECT_EQ(r.sampleable(), 3);
  for (int64_t j = 0; j < 4; ++j) EXPECT_EQ(r.Priority(j), 0.0);
  Rng rng(4);
  TransitionBatch b;
  for (int k = 0; k < 200; ++k) {
    r.SamplePrioritized(3, 0.4, rng, b);
    for (int64_t e : b.entries) {
      EXPECT_GE(e, 4);
      EXPECT_LE(e, 6);
    }
  }
  // an update of a transition that has been overwritten since its batch is ignored
  const std::vector<int64_t> gone = {1};
  const std::vector<float> td = {100.0f};
  r.UpdatePriorities(gone, td, 1e-6);
  EXPECT_EQ(r.max_priority(), 1.0);
}

TEST(TransitionReplay, SaveRestoreContinuesIdentically) {
  TransitionReplayOptions o = Scalar(20, 3, 0.9);
  o.prioritized = true;
  TransitionReplay a(o);
  Rng fill(5);
  a.BeginEpisode(One(0));
  for (int j = 0; j < 33; ++j) {
    const bool end = j % 11 == 10;
    a.Add(static_cast<int>(fill.Below(3)), static_cast<float>(fill.Normal()), end, false, One(j + 1.0f));
    if (end) a.BeginEpisode(One(-j - 1.0f));
  }
  const std::vector<int64_t> entries = {30, 31};
  const std::vector<float> td = {0.25f, 2.0f};
  a.UpdatePriorities(entries, td, 1e-6);
  ByteWriter w;
  a.Save(w);
  const std::vector<uint8_t> bytes = w.Take();
  TransitionReplay b(o);
  ByteReader rd(bytes, "replay");
  b.Restore(rd);
  rd.ExpectEnd();
  EXPECT_EQ(b.written(), a.written());
  EXPECT_EQ(b.sampleable(), a.sampleable());
  Rng ra(7), rb(7);
  TransitionBatch ba, bb;
  for (int k = 0; k < 20; ++k) {
    a.SamplePrioritized(8, 0.5, ra, ba);
    b.SamplePrioritized(8, 0.5, rb, bb);
    EXPECT_EQ(ba.entries, bb.entries);
    EXPECT_EQ(ba.weights, bb.weights);
    EXPECT_EQ(ba.returns, bb.returns);
    EXPECT_TRUE(ba.obs == bb.obs);
  }
  // another replay shape is refused, and so is a cut-off buffer
  TransitionReplayOptions other = o;
  other.n_step = 1;
  TransitionReplay c(other);
  ByteReader rc(bytes, "replay");
  EXPECT_THROW(c.Restore(rc), InputError);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(bytes.size() / 2));
  TransitionReplay d(o);
  ByteReader rcut(cut, "replay");
  EXPECT_THROW(d.Restore(rcut), InputError);
  EXPECT_EQ(d.written(), 0);
}

TEST(TransitionReplay, TooSmallACapacityIsBadInput) { EXPECT_THROW(TransitionReplay(Scalar(3, 3, 0.9)), InputError); }

}  // namespace
}  // namespace asyncrl::replay
