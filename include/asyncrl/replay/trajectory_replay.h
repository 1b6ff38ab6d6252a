// A worker's own replay of whole trajectories, for ACER (Wang et al. 2017, §4: "each
// thread keeps a replay memory of up to 50,000 frames"; trajectories of k = 20 steps are
// sampled uniformly and replayed whole).
//
// A trajectory of T steps (1 <= T <= max_length) holds the observations x_0 .. x_T (x_T
// is the observation after the last step: the bootstrap state of a cut, the final state of
// an episode), and per step the action a_t, the reward r_t and the behaviour policy
// mu(.|x_t) over all actions. Trajectories never span an episode end: a rollout stops there.
//
// Storage: three FIFO rings, sized at construction (uninitialised, so their pages are
// touched only as the replay fills) and never reallocated:
//   frames        a stream of observation frames. An observation is `stack` frames of
//                 `frame_size` values, the newest last (a pixel FrameStack); a vector
//                 observation is one frame (stack 1). Consecutive observations of an
//                 episode share stack - 1 frames, so each step stores only its newest frame,
//                 and an observation is named by the id f of its newest frame: it is frames
//                 f - stack + 1 .. f. A trajectory that does not continue the previous one
//                 (an episode start) stores its first observation's whole stack; one that
//                 does (a rollout cut mid-episode) begins at the previous one's x_T, so
//                 each frame is stored once. Frames are floats (kFloat) or bytes (kUint8,
//                 for pixel values v / 255: exact, four times smaller).
//   steps         per step: a_t (i32), r_t (f32), mu(.|x_t) (num_actions f32).
//   trajectories  per trajectory: id of its first step, id of x_0's newest frame, T, and
//                 whether x_T is terminal. Step t's observation is frame first_frame + t.
// Ids are monotonic 64-bit counters, a ring slot is id mod ring size. Before a frame or a
// step is written, the oldest whole trajectories are evicted until it fits; a trajectory
// becomes visible to readers only when End commits it. So a reader never sees a
// trajectory that is being written, and never one whose data has been overwritten:
// sampling cannot cross a trajectory boundary or the write head.
//
// Capacity: at most `capacity` steps, in at most `capacity` trajectories, with at most
// capacity + stack * (max_length + 2) frames. Frames bind first when episodes are short:
// each episode start costs stack extra frames (and a vector env one final observation per
// episode), so the replay then holds a few steps fewer than capacity. Memory is therefore
// bounded by BytesPerStep() * capacity plus the small frame slack (ReservedBytes()).
//
// Not thread-safe: one worker owns it (STYLE habit 2).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include "asyncrl/util/byte_io.h"

namespace asyncrl::replay {

struct TrajectoryReplayOptions {
  enum class Encoding { kFloat, kUint8 };
  int64_t capacity = 50000;  // steps (> 0, >= max_length)
  int max_length = 20;       // k: the longest trajectory (>= 1)
  int num_actions = 2;       // entries of mu per step (>= 1)
  int frame_size = 4;        // values per frame (>= 1)
  int stack = 1;             // frames per observation (>= 1)
  Encoding encoding = Encoding::kFloat;
};

class TrajectoryReplay {
 public:
  using Options = TrajectoryReplayOptions;
  using Encoding = TrajectoryReplayOptions::Encoding;

  // Throws InputError for sizes out of range (naming them).
  explicit TrajectoryReplay(const Options& options);
  ~TrajectoryReplay();
  TrajectoryReplay(const TrajectoryReplay&) = delete;
  TrajectoryReplay& operator=(const TrajectoryReplay&) = delete;

  const Options& options() const { return options_; }
  int obs_size() const { return options_.stack * options_.frame_size; }

  // ---- writing: Begin(x_0), one Append per step, End ----
  // Starts a trajectory at observation obs (obs_size() values). When obs equals, bit for
  // bit, the last observation written (the previous trajectory's x_T), the trajectory
  // begins there; otherwise obs's whole stack is stored.
  void Begin(std::span<const float> obs);
  // One step: a_t, r_t, mu(.|x_t) (num_actions values) and x_{t+1}. For stack > 1, x_{t+1}
  // must shift x_t by one frame (its first stack - 1 frames are x_t's last ones), as a
  // FrameStack does; anything else is an internal error. kUint8 observations must be
  // exact multiples of 1/255 in [0, 1].
  void Append(int action, float reward, std::span<const float> mu, std::span<const float> next_obs);
  // Commits the trajectory (at least one step); terminated: x_T is a terminal state.
  void End(bool terminated);
  bool writing() const { return writing_; }

  // ---- reading (committed trajectories only) ----
  size_t size() const { return static_cast<size_t>(traj_end_ - traj_begin_); }
  bool empty() const { return size() == 0; }
  // Steps in the committed trajectories.
  int64_t steps() const { return committed_steps_; }
  // Frames held (those of the committed trajectories and of the last observation).
  int64_t frames() const;

  struct Info {
    int length = 0;
    bool terminated = false;
    int64_t first_step = 0;   // id of step 0
    int64_t first_frame = 0;  // id of x_0's newest frame
  };
  // Trajectory i, 0 the oldest, size() - 1 the newest.
  Info At(size_t i) const;
  // Decodes trajectory i into caller-owned buffers: obs gets obs_size() x (T + 1) values
  // (column-major: x_0 .. x_T), actions and rewards T values, mu num_actions x T values
  // (column-major). Returns T.
  int Gather(size_t i, float* obs, int* actions, float* rewards, float* mu, bool* terminated) const;

  // Forgets every trajectory and the last observation (ids restart at 0).
  void Clear();

  // Bytes one step costs once the replay is full: its frame, action, reward and mu, and a
  // trajectory-table entry (the table has one per step of capacity).
  static size_t BytesPerStep(const Options& options);
  // Bytes of the three rings as allocated (what a full replay keeps resident).
  size_t ReservedBytes() const;
  int64_t frame_capacity() const { return frame_slots_; }

  // Checkpoints: the committed trajectories and the last observation, with their ids, so
  // that a restored replay samples and evicts exactly like the saved one. Save only
  // between trajectories (not writing). Restore reads what Save wrote, checks every count
  // and id against this replay's options and sizes before it changes anything, and throws
  // InputError (through r.Fail) when the bytes do not fit.
  void Save(ByteWriter& w) const;
  void Restore(ByteReader& r);

 private:
  struct Trajectory {
    int64_t first_step;
    int64_t first_frame;
    int32_t length;
    uint8_t terminated;
  };

  size_t frame_bytes() const { return frame_bytes_; }
  uint8_t* FrameSlot(int64_t id) { return frames_.get() + static_cast<size_t>(id % frame_slots_) * frame_bytes_; }
  const uint8_t* FrameSlot(int64_t id) const {
    return frames_.get() + static_cast<size_t>(id % frame_slots_) * frame_bytes_;
  }
  const Trajectory& Traj(int64_t id) const { return table_[static_cast<size_t>(id % table_slots_)]; }
  Trajectory& Traj(int64_t id) { return table_[static_cast<size_t>(id % table_slots_)]; }
  // the oldest frame id still needed
  int64_t LowFrame() const;
  void EvictOldest();
  // evicts until m more frames fit
  void MakeRoomForFrames(int64_t m);
  // encodes frame `k` of obs into the scratch buffer and returns it
  const uint8_t* Encode(std::span<const float> obs, int k);
  void PushFrame(const uint8_t* encoded);
  void DecodeFrame(int64_t id, float* out) const;

  Options options_;
  size_t frame_bytes_;
  int64_t frame_slots_, step_slots_, table_slots_;
  std::unique_ptr<uint8_t[]> frames_;
  std::unique_ptr<int32_t[]> actions_;
  std::unique_ptr<float[]> rewards_;
  std::unique_ptr<float[]> mu_;
  std::unique_ptr<Trajectory[]> table_;
  std::unique_ptr<uint8_t[]> scratch_;  // one encoded observation (stack frames)

  int64_t next_frame_ = 0;  // id of the next frame written
  int64_t next_step_ = 0;   // id of the next step written
  int64_t traj_begin_ = 0, traj_end_ = 0;  // committed trajectory ids [begin, end)
  int64_t committed_steps_ = 0;
  bool has_last_ = false;   // the last observation written (newest frame next_frame_ - 1) is held
  bool writing_ = false;
  Trajectory open_{};       // the trajectory being written
};

}  // namespace asyncrl::replay
