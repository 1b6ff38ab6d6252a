#include "asyncrl/replay/trajectory_replay.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <vector>

#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::replay {
namespace {

using Options = TrajectoryReplayOptions;

// What a test wrote: one trajectory, decoded form.
struct Written {
  std::vector<float> obs;  // obs_size x (T + 1)
  std::vector<int> actions;
  std::vector<float> rewards;
  std::vector<float> mu;
  bool terminated = false;
};

struct Gathered {
  std::vector<float> obs, rewards, mu;
  std::vector<int> actions;
  bool terminated = false;
  int length = 0;
};

Gathered GatherAt(const TrajectoryReplay& replay, size_t i, const Options& o) {
  const int T = replay.At(i).length;
  Gathered g;
  g.obs.resize(static_cast<size_t>(o.frame_size * o.stack) * (T + 1));
  g.actions.resize(T);
  g.rewards.resize(T);
  g.mu.resize(static_cast<size_t>(o.num_actions) * T);
  g.length = replay.Gather(i, g.obs.data(), g.actions.data(), g.rewards.data(), g.mu.data(), &g.terminated);
  return g;
}

void ExpectSame(const Gathered& g, const Written& w) {
  EXPECT_EQ(g.obs, w.obs);
  EXPECT_EQ(g.actions, w.actions);
  EXPECT_EQ(g.rewards, w.rewards);
  EXPECT_EQ(g.mu, w.mu);
  EXPECT_EQ(g.terminated, w.terminated);
}

// A vector env of 2 values per observation: [episode, step within the episode].
std::vector<float> Obs(int episode, int step) { return {static_cast<float>(episode), static_cast<float>(step)}; }

// Writes one trajectory of `length` steps of episode `episode` starting at step `start`;
// step s has action s % 2, reward 10 * episode + s, mu = (s, 1 - s / 100).
Written WriteVector(TrajectoryReplay& replay, int episode, int start, int length, bool terminated) {
  Written w;
  const auto x0 = Obs(episode, start);
  replay.Begin(x0);
  w.obs = x0;
  for (int s = start; s < start + length; ++s) {
    const std::vector<float> mu = {static_cast<float>(s), 1.0f - static_cast<float>(s) / 100.0f};
    const auto next = Obs(episode, s + 1);
    replay.Append(s % 2, static_cast<float>(10 * episode + s), mu, next);
    w.obs.insert(w.obs.end(), next.begin(), next.end());
    w.actions.push_back(s % 2);
    w.rewards.push_back(static_cast<float>(10 * episode + s));
    w.mu.insert(w.mu.end(), mu.begin(), mu.end());
  }
  replay.End(terminated);
  w.terminated = terminated;
  return w;
}

Options VectorOptions(int64_t capacity, int k) {
  Options o;
  o.capacity = capacity;
  o.max_length = k;
  o.num_actions = 2;
  o.frame_size = 2;
  o.stack = 1;
  return o;
}

TEST(TrajectoryReplay, GatherReturnsWhatWasWritten) {
  const Options o = VectorOptions(100, 3);
  TrajectoryReplay replay(o);
  EXPECT_TRUE(replay.empty());
  const Written a = WriteVector(replay, 0, 0, 3, false);  // cut at k
  const Written b = WriteVector(replay, 0, 3, 2, true);   // the episode's end
  const Written c = WriteVector(replay, 1, 0, 3, false);  // a new episode
  ASSERT_EQ(replay.size(), 3u);
  EXPECT_EQ(replay.steps(), 8);
  ExpectSame(GatherAt(replay, 0, o), a);
  ExpectSame(GatherAt(replay, 1, o), b);
  ExpectSame(GatherAt(replay, 2, o), c);
  // b continues a (its x_0 is a's x_3: stored once); c starts an episode (its own x_0)
  EXPECT_EQ(replay.At(1).first_frame, replay.At(0).first_frame + 3);
  EXPECT_EQ(replay.At(2).first_frame, replay.At(1).first_frame + 2 + 1);
  EXPECT_EQ(replay.frames(), 1 + 3 + 2 + 1 + 3);
}

TEST(TrajectoryReplay, RingWrapsAroundAndKeepsTheNewestWholeTrajectories) {
  // 10 steps of capacity, trajectories of 3: after 7 trajectories (21 steps) the ring has
  // wrapped twice and holds the newest three whole trajectories (9 steps)
  const Options o = VectorOptions(10, 3);
  TrajectoryReplay replay(o);
  std::vector<Written> written;
  for (int j = 0; j < 7; ++j) written.push_back(WriteVector(replay, 0, 3 * j, 3, false));
  ASSERT_EQ(replay.size(), 3u);
  EXPECT_EQ(replay.steps(), 9);
  bool wrapped = false;
  for (size_t i = 0; i < replay.size(); ++i) {
    const auto info = replay.At(i);
    EXPECT_EQ(info.first_step, 3 * (4 + static_cast<int64_t>(i)));
    // a trajectory whose steps straddle the end of the step ring
    wrapped = wrapped || (info.first_step % o.capacity) + info.length > o.capacity;
    ExpectSame(GatherAt(replay, i, o), written[4 + i]);
  }
  EXPECT_TRUE(wrapped) << "the test must read a trajectory across the ring's end";
  // the frame ring (capacity + stack * (k + 2) = 15 slots) wrapped too: x_3 of the newest
  // trajectory has frame id 21, in slot 6
  EXPECT_GE(replay.At(2).first_frame + 3, replay.frame_capacity());
}

TEST(TrajectoryReplay, SamplingNeverCrossesATrajectoryBoundaryOrTheWriteHead) {
  // random episode lengths and cut points over many wrap-arounds; every trajectory read
  // back is one that was written, whole, with its own steps only
  const uint64_t seed = 17;
  std::printf("[   seed   ] %llu\n", static_cast<unsigned long long>(seed));
  const Options o = VectorOptions(50, 5);
  TrajectoryReplay replay(o);
  Rng rng(seed);
  std::map<int64_t, Written> by_first_step;
  int64_t step_id = 0;
  for (int episode = 0; episode < 300; ++episode) {
    const int length = 1 + static_cast<int>(rng.Below(12));
    const bool terminated = rng.Below(2) == 0;
    int s = 0;
    while (s < length) {
      const int t = std::min<int>(length - s, 1 + static_cast<int>(rng.Below(5)));
      const bool end = s + t == length;
      by_first_step[step_id] = WriteVector(replay, episode, s, t, end && terminated);
      step_id += t;
      s += t;
      // the held trajectories are the newest ones, contiguous, and within capacity
      ASSERT_LE(replay.steps(), o.capacity);
      ASSERT_LE(replay.frames(), replay.frame_capacity());
      const auto newest = replay.At(replay.size() - 1);
      ASSERT_EQ(newest.first_step + newest.length, step_id);
      for (int draw = 0; draw < 3; ++draw) {
        const size_t i = static_cast<size_t>(rng.Below(replay.size()));
        const auto info = replay.At(i);
        const Gathered g = GatherAt(replay, i, o);
        ASSERT_TRUE(by_first_step.count(info.first_step));
        ExpectSame(g, by_first_step[info.first_step]);
        // one episode, consecutive steps
        for (int c = 1; c <= g.length; ++c) {
          ASSERT_EQ(g.obs[2 * c], g.obs[0]);
          ASSERT_EQ(g.obs[2 * c + 1], g.obs[1] + static_cast<float>(c));
        }
      }
    }
  }
  // with episodes this short the frames (one final observation per episode) bind first
  EXPECT_GE(replay.steps(), o.capacity - 15);
}

TEST(TrajectoryReplay, PixelFramesAreStoredOnceAndComeBackExactly) {
  // a frame stack of 4 frames of 3 bytes; frame f has values (f, f + 1, f + 2) / 255
  Options o;
  o.capacity = 100;
  o.max_length = 3;
  o.num_actions = 2;
  o.frame_size = 3;
  o.stack = 4;
  o.encoding = Options::Encoding::kUint8;
  TrajectoryReplay replay(o);
  const auto frame = [](int f) {
    return std::vector<float>{static_cast<float>(f) / 255.0f, static_cast<float>(f + 1) / 255.0f,
                              static_cast<float>(f + 2) / 255.0f};
  };
  // the observation whose newest frame is f; a reset observation repeats its first frame
  const auto stack_obs = [&](int f, int reset_frame) {
    std::vector<float> obs;
    for (int k = 3; k >= 0; --k) {
      const auto fr = frame(std::max(f - k, reset_frame));
      obs.insert(obs.end(), fr.begin(), fr.end());
    }
    return obs;
  };
  const std::vector<float> mu = {0.25f, 0.75f};
  std::vector<std::vector<float>> expect_obs;
  int f = 10;
  for (int traj = 0; traj < 2; ++traj) {  // two cuts of one episode that began at frame 10
    replay.Begin(stack_obs(f, 10));
    std::vector<float> all = stack_obs(f, 10);
    for (int s = 0; s < 3; ++s) {
      ++f;
      const auto next = stack_obs(f, 10);
      replay.Append(s, 0.5f, mu, next);
      all.insert(all.end(), next.begin(), next.end());
    }
    replay.End(false);
    expect_obs.push_back(all);
  }
  // 4 frames for the reset stack, then one per step: 10 frames for 6 steps
  EXPECT_EQ(replay.frames(), 4 + 6);
  for (size_t i = 0; i < 2; ++i) EXPECT_EQ(GatherAt(replay, i, o).obs, expect_obs[i]);
  // a new episode stores its whole reset stack again
  replay.Begin(stack_obs(50, 50));
  replay.Append(0, 0.0f, mu, stack_obs(51, 50));
  replay.End(true);
  EXPECT_EQ(replay.frames(), 10 + 4 + 1);
  EXPECT_EQ(TrajectoryReplay::BytesPerStep(o), 3u + 4u + 4u + 8u + 24u);
}

TEST(TrajectoryReplay, Uint8FramesRejectValuesThatAreNotPixels) {
  Options o = VectorOptions(10, 2);
  o.encoding = Options::Encoding::kUint8;
  TrajectoryReplay replay(o);
  EXPECT_THROW(replay.Begin(std::vector<float>{0.5f, 0.0f}), InternalError);
}

TEST(TrajectoryReplay, BadSizesAreInputErrors) {
  EXPECT_THROW(TrajectoryReplay{VectorOptions(2, 3)}, InputError);  // capacity < k
  Options o = VectorOptions(10, 2);
  o.stack = 0;
  EXPECT_THROW(TrajectoryReplay{o}, InputError);
}

std::vector<uint8_t> Saved(const TrajectoryReplay& replay) {
  ByteWriter w;
  replay.Save(w);
  return w.Take();
}

TEST(TrajectoryReplay, SaveAndRestoreContinueExactly) {
  const Options o = VectorOptions(10, 3);
  TrajectoryReplay a(o);
  for (int j = 0; j < 5; ++j) WriteVector(a, 0, 3 * j, 3, false);
  WriteVector(a, 0, 15, 1, true);
  const std::vector<uint8_t> bytes = Saved(a);
  TrajectoryReplay b(o);
  WriteVector(b, 7, 0, 2, false);  // restore replaces whatever was there
  ByteReader r(bytes, "replay");
  b.Restore(r);
  r.ExpectEnd();
  EXPECT_EQ(Saved(b), bytes);
  ASSERT_EQ(b.size(), a.size());
  for (size_t i = 0; i < a.size(); ++i) {
    const Gathered ga = GatherAt(a, i, o), gb = GatherAt(b, i, o);
    EXPECT_EQ(ga.obs, gb.obs);
    EXPECT_EQ(ga.rewards, gb.rewards);
  }
  // both go on alike: same evictions, same ids
  for (int j = 0; j < 4; ++j) {
    WriteVector(a, 1, 3 * j, 3, false);
    WriteVector(b, 1, 3 * j, 3, false);
  }
  EXPECT_EQ(Saved(a), Saved(b));
}

TEST(TrajectoryReplay, RestoreRejectsBytesThatDoNotFit) {
  const Options o = VectorOptions(10, 3);
  TrajectoryReplay a(o);
  for (int j = 0; j < 4; ++j) WriteVector(a, 0, 3 * j, 3, false);
  const std::vector<uint8_t> bytes = Saved(a);
  // another capacity
  TrajectoryReplay other(VectorOptions(20, 3));
  ByteReader r1(bytes, "replay");
  EXPECT_THROW(other.Restore(r1), InputError);
  // cut short
  TrajectoryReplay b(o);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.end() - 5);
  ByteReader r2(cut, "replay");
  EXPECT_THROW(b.Restore(r2), InputError);
  EXPECT_TRUE(b.empty());  // nothing changed
  // an implausible trajectory count (traj_end, after the 6 header fields and 3 counters)
  std::vector<uint8_t> bad = bytes;
  const size_t traj_end_offset = 4 + 1 + 4 * 4 + 8 + 8 + 8 + 1 + 8;
  bad[traj_end_offset + 7] = 0x10;
  ByteReader r3(bad, "replay");
  EXPECT_THROW(b.Restore(r3), InputError);
  // every single-byte flip either restores something consistent or is an InputError
  for (size_t i = 0; i < bytes.size(); ++i) {
    std::vector<uint8_t> flipped = bytes;
    flipped[i] ^= 0x5a;
    TrajectoryReplay c(o);
    ByteReader r(flipped, "replay");
    try {
      c.Restore(r);
      EXPECT_LE(c.steps(), o.capacity);
    } catch (const InputError&) {
    }
  }
}

}  // namespace
}  // namespace asyncrl::replay
