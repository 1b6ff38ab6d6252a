// The transition replay of the DQN path (Mnih et al. 2015, "replay memory"), owned by one
// worker: a ring of the last `capacity` env steps, sampled uniformly or in proportion to
// priority (Schaul et al. 2016), with n-step returns built at sample time.
//
// Storage. Each step is one entry: the newest frame of its observation, the action taken,
// the reward received and how the step ended (terminated / truncated / not). The final
// observation of an episode is an entry of its own (no action): it is the bootstrap state
// of a truncated episode. Observations are rebuilt from frames on demand, so a pixel frame
// stack keeps each frame once (DESIGN.md, "frames stored once"): observation j is frames
// j-stack+1 .. j, oldest first, where frames before the episode's first entry repeat the
// first frame, exactly as env::FrameStack fills its slots at a reset. Vector observations
// are one frame (stack 1). Quantized frames (pixel observations, values k / 255) are kept as
// uint8 and decoded with FrameToObs's arithmetic, k / 255.0f, so they come back bit for bit.
//
// Transitions. The transition at entry j (one with an action) is
//   R = sum_{k<m} gamma^k r_{j+k},  discount = gamma^m (0 when step j+m-1 terminated),
//   next observation = observation j+m,
// with m = n, or fewer when the episode ends first (a terminated end: no bootstrap; a
// truncated end: bootstrap from the final observation, discount gamma^m). It can be sampled
// once its m steps are stored ("complete") and while every frame it needs is still in the
// ring (j >= written - capacity + stack - 1).
//
// Priorities (prioritized only). A complete transition enters the sum tree with the largest
// priority seen so far; UpdatePriorities sets p = (|delta| + eps)^alpha. P(j) = p_j / sum p,
// importance weights w_j = (N P(j))^-beta / max_batch w, N = the number of sampleable
// transitions (Schaul et al. 2016, eq. 1 and Algorithm 1; normalised over the batch).
// Sampling is stratified: the batch's i-th draw is uniform in [i, i + 1) * total / B.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "asyncrl/nn/model.h"
#include "asyncrl/replay/sum_tree.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::replay {

struct TransitionReplayOptions {
  int64_t capacity = 100000;  // entries (env steps plus one per episode end); > stack + n
  int frame_size = 1;         // floats per frame
  int stack = 1;              // frames per observation
  bool quantized = false;     // frames hold k / 255 values: stored as uint8
  int n_step = 1;             // >= 1
  double gamma = 0.99;
  bool prioritized = false;
  double alpha = 0.6;  // priority exponent
};

// A sampled batch, one column per transition; allocated once for a batch size.
struct TransitionBatch {
  nn::Matrix obs, next_obs;  // obs_size x B
  std::vector<int> actions;
  std::vector<float> returns;    // R
  std::vector<float> discounts;  // gamma^m, or 0 after a terminated step
  std::vector<float> weights;    // importance weights (1 when uniform)
  std::vector<int64_t> entries;  // absolute entry index of each transition (UpdatePriorities)
  int steps = 0;                 // m of the first column, for tests
};

class TransitionReplay {
 public:
  explicit TransitionReplay(const TransitionReplayOptions& options);

  const TransitionReplayOptions& options() const { return options_; }
  int obs_size() const { return options_.frame_size * options_.stack; }

  // Recording. An episode is BeginEpisode(first observation), then one Add per step with
  // the observation that followed it. Add after a terminated or truncated step ends the
  // episode; the next one needs BeginEpisode. Observations are obs_size() floats; only
  // their newest frame (the last frame_size floats) is stored.
  void BeginEpisode(std::span<const float> obs);
  void Add(int action, float reward, bool terminated, bool truncated, std::span<const float> next_obs);
  bool in_episode() const { return in_episode_; }

  // Transitions that can be sampled now.
  int64_t sampleable() const { return sampleable_; }
  // Entries written since construction (or Clear).
  int64_t written() const { return written_; }

  // Fills batch with B transitions drawn uniformly from the sampleable ones (with
  // replacement). Requires sampleable() > 0.
  void SampleUniform(int batch_size, Rng& rng, TransitionBatch& batch) const;
  // Proportional prioritized sampling with importance exponent beta; requires prioritized
  // and sampleable() > 0.
  void SamplePrioritized(int batch_size, double beta, Rng& rng, TransitionBatch& batch) const;
  // p = (|td_error| + eps)^alpha for the transitions of the last batch; entries that were
  // overwritten since are skipped.
  void UpdatePriorities(std::span<const int64_t> entries, std::span<const float> td_errors, double eps);
  // The stored priority of entry j's transition (0 when it is not sampleable).
  double Priority(int64_t entry) const;
  double max_priority() const { return max_priority_; }

  // Observation of entry j (obs_size() floats), rebuilt from the stored frames.
  void Observation(int64_t entry, std::span<float> out) const;
  // The transition at entry j, written into column col of batch (sized by the caller).
  // Returns m, its number of steps. Requires Sampleable(j).
  int Transition(int64_t entry, TransitionBatch& batch, int col) const;
  bool Sampleable(int64_t entry) const;

  // Empties the replay (keeps the storage).
  void Clear();

  // Everything, priorities included: the options it was built with (checked on restore),
  // the counters and the stored entries. Restore throws InputError when the bytes do not
  // fit this replay's options.
  void Save(ByteWriter& w) const;
  void Restore(ByteReader& r);

 private:
  enum Flag : uint8_t {
    kFirst = 1,       // first entry of an episode
    kAction = 2,      // a step (action, reward); absent on an episode's final entry
    kTerminated = 4,  // the step from this entry terminated the episode
    kTruncated = 8,   // ... was truncated
    kComplete = 16,   // its transition has all its steps stored
  };
  size_t Slot(int64_t entry) const { return static_cast<size_t>(entry % options_.capacity); }
  int64_t Oldest() const { return written_ - options_.capacity + options_.stack - 1; }  // first sampleable
  void Write(std::span<const float> obs, uint8_t flags);
  void Complete(int64_t entry);
  void Drop(int64_t entry);

  TransitionReplayOptions options_;
  std::vector<float> frames_f32_;   // capacity x frame_size (unquantized)
  std::vector<uint8_t> frames_u8_;  // capacity x frame_size (quantized)
  std::vector<int32_t> actions_;
  std::vector<float> rewards_;
  std::vector<uint8_t> flags_;
  std::vector<double> gamma_pow_;  // gamma^0 .. gamma^n
  SumTree tree_;                   // 1 leaf when not prioritized
  int64_t written_ = 0;
  int64_t episode_start_ = 0;  // entry of the current episode's first observation
  bool in_episode_ = false;
  int64_t sampleable_ = 0;
  double max_priority_ = 1.0;
};

}  // namespace asyncrl::replay
