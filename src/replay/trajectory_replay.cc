#include "asyncrl/replay/trajectory_replay.h"

#include <cmath>
#include <cstring>

#include "asyncrl/util/error.h"

namespace asyncrl::replay {
namespace {

constexpr uint32_t kReplayStateVersion = 1;
// ids beyond this are implausible in a checkpoint (2^62 steps or frames)
constexpr int64_t kMaxId = int64_t{1} << 62;

}  // namespace

TrajectoryReplay::TrajectoryReplay(const Options& options) : options_(options) {
  const auto need = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("trajectory replay: " + what);
  };
  need(options.max_length >= 1, Format("max_length ", options.max_length, " must be >= 1"));
  need(options.capacity >= options.max_length && options.capacity <= (int64_t{1} << 40),
       Format("capacity ", options.capacity, " must be in [max_length = ", options.max_length, ", 2^40] steps"));
  need(options.num_actions >= 1, Format("num_actions ", options.num_actions, " must be >= 1"));
  need(options.frame_size >= 1, Format("frame_size ", options.frame_size, " must be >= 1"));
  need(options.stack >= 1, Format("stack ", options.stack, " must be >= 1"));
  frame_bytes_ = static_cast<size_t>(options.frame_size) * (options.encoding == Encoding::kUint8 ? 1 : sizeof(float));
  step_slots_ = options.capacity;
  table_slots_ = options.capacity;
  // room for the open trajectory and the last observation beyond the capacity
  frame_slots_ = options.capacity + static_cast<int64_t>(options.stack) * (options.max_length + 2);
  // default-initialised: untouched pages cost no memory until the replay reaches them
  frames_.reset(new uint8_t[static_cast<size_t>(frame_slots_) * frame_bytes_]);
  actions_.reset(new int32_t[static_cast<size_t>(step_slots_)]);
  rewards_.reset(new float[static_cast<size_t>(step_slots_)]);
  mu_.reset(new float[static_cast<size_t>(step_slots_) * static_cast<size_t>(options.num_actions)]);
  table_.reset(new Trajectory[static_cast<size_t>(table_slots_)]);
  scratch_.reset(new uint8_t[frame_bytes_ * static_cast<size_t>(options.stack)]);
}

TrajectoryReplay::~TrajectoryReplay() = default;

size_t TrajectoryReplay::BytesPerStep(const Options& o) {
  const size_t frame = static_cast<size_t>(o.frame_size) * (o.encoding == Encoding::kUint8 ? 1 : sizeof(float));
  return frame + sizeof(int32_t) + sizeof(float) + sizeof(float) * static_cast<size_t>(o.num_actions) +
         sizeof(Trajectory);
}

size_t TrajectoryReplay::ReservedBytes() const {
  return static_cast<size_t>(frame_slots_) * frame_bytes_ +
         static_cast<size_t>(step_slots_) * (sizeof(int32_t) + sizeof(float) +
                                             sizeof(float) * static_cast<size_t>(options_.num_actions)) +
         static_cast<size_t>(table_slots_) * sizeof(Trajectory);
}

int64_t TrajectoryReplay::LowFrame() const {
  const int64_t stack = options_.stack;
  if (traj_end_ > traj_begin_) return Traj(traj_begin_).first_frame - stack + 1;
  if (writing_) return open_.first_frame - stack + 1;
  if (has_last_) return next_frame_ - stack;
  return next_frame_;
}

int64_t TrajectoryReplay::frames() const { return next_frame_ - LowFrame(); }

TrajectoryReplay::Info TrajectoryReplay::At(size_t i) const {
  ASYNCRL_CHECK_LT(i, size());
  const Trajectory& t = Traj(traj_begin_ + static_cast<int64_t>(i));
  return {t.length, t.terminated != 0, t.first_step, t.first_frame};
}

void TrajectoryReplay::EvictOldest() {
  ASYNCRL_CHECK(traj_end_ > traj_begin_, "the replay is too small for one trajectory");
  committed_steps_ -= Traj(traj_begin_).length;
  ++traj_begin_;
}

void TrajectoryReplay::MakeRoomForFrames(int64_t m) {
  while (next_frame_ + m - LowFrame() > frame_slots_) EvictOldest();
}

const uint8_t* TrajectoryReplay::Encode(std::span<const float> obs, int k) {
  const int n = options_.frame_size;
  const float* src = obs.data() + static_cast<size_t>(k) * static_cast<size_t>(n);
  uint8_t* dst = scratch_.get() + static_cast<size_t>(k) * frame_bytes_;
  if (options_.encoding == Encoding::kFloat) {
    std::memcpy(dst, src, frame_bytes_);
    return dst;
  }
  for (int i = 0; i < n; ++i) {
    const long u = std::lrint(src[i] * 255.0f);
    // the frame must come back bit for bit as FrameToObs makes it (u / 255.0f)
    ASYNCRL_CHECK(u >= 0 && u <= 255 && static_cast<float>(u) / 255.0f == src[i],
                  "a uint8 replay frame must hold multiples of 1/255 in [0, 1]; got ", src[i]);
    dst[i] = static_cast<uint8_t>(u);
  }
  return dst;
}

void TrajectoryReplay::PushFrame(const uint8_t* encoded) {
  std::memcpy(FrameSlot(next_frame_), encoded, frame_bytes_);
  ++next_frame_;
}

void TrajectoryReplay::DecodeFrame(int64_t id, float* out) const {
  const uint8_t* src = FrameSlot(id);
  if (options_.encoding == Encoding::kFloat) {
    std::memcpy(out, src, frame_bytes_);
    return;
  }
  for (int i = 0; i < options_.frame_size; ++i) out[i] = static_cast<float>(src[i]) / 255.0f;
}

void TrajectoryReplay::Begin(std::span<const float> obs) {
  ASYNCRL_CHECK(!writing_, "Begin while a trajectory is open");
  ASYNCRL_CHECK_EQ(obs.size(), static_cast<size_t>(obs_size()));
  const int stack = options_.stack;
  for (int k = 0; k < stack; ++k) Encode(obs, k);
  bool continues = has_last_;
  for (int k = 0; k < stack && continues; ++k) {
    continues = std::memcmp(FrameSlot(next_frame_ - stack + k), scratch_.get() + k * frame_bytes_, frame_bytes_) == 0;
  }
  if (!continues) {
    has_last_ = false;  // the old last observation is no longer needed
    MakeRoomForFrames(stack);
    for (int k = 0; k < stack; ++k) PushFrame(scratch_.get() + k * frame_bytes_);
  }
  open_ = {next_step_, next_frame_ - 1, 0, 0};
  writing_ = true;
  has_last_ = true;
}

void TrajectoryReplay::Append(int action, float reward, std::span<const float> mu, std::span<const float> next_obs) {
  ASYNCRL_CHECK(writing_, "Append outside Begin/End");
  ASYNCRL_CHECK_LT(open_.length, options_.max_length);
  ASYNCRL_CHECK_EQ(mu.size(), static_cast<size_t>(options_.num_actions));
  ASYNCRL_CHECK_EQ(next_obs.size(), static_cast<size_t>(obs_size()));
  const int stack = options_.stack;
  for (int k = 0; k < stack; ++k) Encode(next_obs, k);
  for (int k = 0; k + 1 < stack; ++k) {
    // frame k of x_{t+1} is frame k + 1 of x_t
    ASYNCRL_CHECK(std::memcmp(FrameSlot(next_frame_ - stack + 1 + k), scratch_.get() + k * frame_bytes_,
                              frame_bytes_) == 0,
                  "consecutive observations must share ", stack - 1, " frames (a frame stack)");
  }
  MakeRoomForFrames(1);
  PushFrame(scratch_.get() + static_cast<size_t>(stack - 1) * frame_bytes_);
  // the step ring: evict until this step fits beside the open trajectory's earlier steps
  while (next_step_ + 1 - (traj_end_ > traj_begin_ ? Traj(traj_begin_).first_step : open_.first_step) > step_slots_) {
    EvictOldest();
  }
  const size_t slot = static_cast<size_t>(next_step_ % step_slots_);
  actions_[slot] = action;
  rewards_[slot] = reward;
  std::memcpy(mu_.get() + slot * static_cast<size_t>(options_.num_actions), mu.data(), mu.size() * sizeof(float));
  ++next_step_;
  ++open_.length;
}

void TrajectoryReplay::End(bool terminated) {
  ASYNCRL_CHECK(writing_, "End without Begin");
  ASYNCRL_CHECK(open_.length >= 1, "a trajectory needs at least one step");
  while (traj_end_ - traj_begin_ + 1 > table_slots_) EvictOldest();
  open_.terminated = terminated ? 1 : 0;
  Traj(traj_end_) = open_;
  ++traj_end_;
  committed_steps_ += open_.length;
  writing_ = false;
}

int TrajectoryReplay::Gather(size_t i, float* obs, int* actions, float* rewards, float* mu, bool* terminated) const {
  const Info info = At(i);
  const int stack = options_.stack;
  const size_t n = static_cast<size_t>(options_.frame_size);
  const size_t obs_n = static_cast<size_t>(obs_size());
  for (int t = 0; t <= info.length; ++t) {
    float* col = obs + static_cast<size_t>(t) * obs_n;
    const int64_t newest = info.first_frame + t;
    for (int k = 0; k < stack; ++k) DecodeFrame(newest - stack + 1 + k, col + static_cast<size_t>(k) * n);
  }
  const size_t A = static_cast<size_t>(options_.num_actions);
  for (int t = 0; t < info.length; ++t) {
    const size_t slot = static_cast<size_t>((info.first_step + t) % step_slots_);
    actions[t] = actions_[slot];
    rewards[t] = rewards_[slot];
    std::memcpy(mu + static_cast<size_t>(t) * A, mu_.get() + slot * A, A * sizeof(float));
  }
  *terminated = info.terminated;
  return info.length;
}

void TrajectoryReplay::Clear() {
  next_frame_ = next_step_ = traj_begin_ = traj_end_ = committed_steps_ = 0;
  has_last_ = writing_ = false;
}

// Layout (little-endian):
//   u32 version; u8 encoding, u32 frame_size, u32 stack, u32 num_actions, u32 max_length,
//   i64 capacity (must all match this replay)
//   i64 next_frame, i64 next_step, u8 has_last, i64 traj_begin, i64 traj_end
//   per trajectory: i64 first_step, i64 first_frame, i32 length, u8 terminated
//   i64 low_frame, then frames low_frame .. next_frame - 1 (frame_bytes each)
//   steps first_step(oldest) .. next_step - 1: i32 action, f32 reward, num_actions f32 mu
void TrajectoryReplay::Save(ByteWriter& w) const {
  ASYNCRL_CHECK(!writing_, "Save while a trajectory is open");
  w.WriteU32(kReplayStateVersion);
  w.WriteU8(options_.encoding == Encoding::kUint8 ? 1 : 0);
  w.WriteU32(static_cast<uint32_t>(options_.frame_size));
  w.WriteU32(static_cast<uint32_t>(options_.stack));
  w.WriteU32(static_cast<uint32_t>(options_.num_actions));
  w.WriteU32(static_cast<uint32_t>(options_.max_length));
  w.WriteI64(options_.capacity);
  w.WriteI64(next_frame_);
  w.WriteI64(next_step_);
  w.WriteBool(has_last_);
  w.WriteI64(traj_begin_);
  w.WriteI64(traj_end_);
  for (int64_t id = traj_begin_; id < traj_end_; ++id) {
    const Trajectory& t = Traj(id);
    w.WriteI64(t.first_step);
    w.WriteI64(t.first_frame);
    w.WriteI32(t.length);
    w.WriteU8(t.terminated);
  }
  const int64_t low = LowFrame();
  w.WriteI64(low);
  for (int64_t id = low; id < next_frame_; ++id) w.WriteRaw(std::span<const uint8_t>(FrameSlot(id), frame_bytes_));
  const int64_t first_step = traj_end_ > traj_begin_ ? Traj(traj_begin_).first_step : next_step_;
  const size_t A = static_cast<size_t>(options_.num_actions);
  for (int64_t id = first_step; id < next_step_; ++id) {
    const size_t slot = static_cast<size_t>(id % step_slots_);
    w.WriteI32(actions_[slot]);
    w.WriteF32(rewards_[slot]);
    for (size_t a = 0; a < A; ++a) w.WriteF32(mu_[slot * A + a]);
  }
}

void TrajectoryReplay::Restore(ByteReader& r) {
  const uint32_t version = r.ReadU32();
  if (version != kReplayStateVersion) r.Fail(Format("replay version ", version, ", expected ", kReplayStateVersion));
  const bool uint8 = r.ReadU8() != 0;
  const uint32_t frame_size = r.ReadU32(), stack = r.ReadU32(), num_actions = r.ReadU32(), max_length = r.ReadU32();
  const int64_t capacity = r.ReadI64();
  if (uint8 != (options_.encoding == Encoding::kUint8) || frame_size != static_cast<uint32_t>(options_.frame_size) ||
      stack != static_cast<uint32_t>(options_.stack) || num_actions != static_cast<uint32_t>(options_.num_actions) ||
      max_length != static_cast<uint32_t>(options_.max_length) || capacity != options_.capacity) {
    r.Fail(Format("replay of ", capacity, " steps, k ", max_length, ", ", num_actions, " actions, frames of ",
                  frame_size, uint8 ? " bytes" : " floats", " x ", stack, " does not fit this worker's (", options_.capacity,
                  " steps, k ", options_.max_length, ", ", options_.num_actions, " actions, frames of ",
                  options_.frame_size, options_.encoding == Encoding::kUint8 ? " bytes" : " floats", " x ",
                  options_.stack, "); was checkpoint.include_replay or the replay config changed?"));
  }
  const int64_t next_frame = r.ReadI64(), next_step = r.ReadI64();
  const bool has_last = r.ReadBool();
  const int64_t traj_begin = r.ReadI64(), traj_end = r.ReadI64();
  if (next_frame < 0 || next_frame > kMaxId || next_step < 0 || next_step > kMaxId || traj_begin < 0 ||
      traj_end < traj_begin || traj_end > kMaxId || traj_end - traj_begin > table_slots_) {
    r.Fail(Format("implausible replay counters: next frame ", next_frame, ", next step ", next_step, ", trajectories ",
                  traj_begin, "..", traj_end));
  }
  // the table entries: 21 bytes each, checked against what is left before they are read
  const int64_t n = traj_end - traj_begin;
  if (static_cast<uint64_t>(n) * 21 > r.remaining()) r.Fail(Format("replay of ", n, " trajectories is truncated"));
  const int64_t stack_i = options_.stack;
  std::unique_ptr<Trajectory[]> table(new Trajectory[static_cast<size_t>(n)]);
  int64_t expect_step = -1, min_frame = 0, steps = 0;
  for (int64_t j = 0; j < n; ++j) {
    Trajectory& t = table[static_cast<size_t>(j)];
    t.first_step = r.ReadI64();
    t.first_frame = r.ReadI64();
    t.length = r.ReadI32();
    t.terminated = r.ReadU8();
    if (t.length < 1 || t.length > options_.max_length || t.terminated > 1) {
      r.Fail(Format("replay trajectory ", j, " has length ", t.length, " (1..", options_.max_length, ")"));
    }
    if ((expect_step >= 0 && t.first_step != expect_step) || t.first_step < 0 ||
        t.first_frame - stack_i + 1 < min_frame || t.first_frame + t.length >= next_frame) {
      r.Fail(Format("replay trajectory ", j, " has inconsistent ids (step ", t.first_step, ", frame ", t.first_frame,
                    ")"));
    }
    expect_step = t.first_step + t.length;
    min_frame = t.first_frame + t.length - stack_i + 1;
    steps += t.length;
  }
  if (n > 0 && expect_step != next_step) r.Fail("replay trajectories do not end at the write head");
  const int64_t low = r.ReadI64();
  const int64_t expect_low = n > 0 ? table[0].first_frame - stack_i + 1 : (has_last ? next_frame - stack_i : next_frame);
  if (low != expect_low || low < 0 || next_frame - low > frame_slots_ || (has_last && next_frame - low < stack_i)) {
    r.Fail(Format("replay frames ", low, "..", next_frame, " do not fit (expected from ", expect_low, ", at most ",
                  frame_slots_, " frames)"));
  }
  const int64_t first_step = n > 0 ? table[0].first_step : next_step;
  if (next_step - first_step > step_slots_) r.Fail(Format("replay holds ", next_step - first_step, " steps, capacity ", step_slots_));
  const size_t A = static_cast<size_t>(options_.num_actions);
  const uint64_t frame_payload = static_cast<uint64_t>(next_frame - low) * frame_bytes_;
  const uint64_t step_payload = static_cast<uint64_t>(next_step - first_step) * (8 + 4 * A);
  if (frame_payload + step_payload > r.remaining()) r.Fail("replay data is truncated");
  // everything checked: now change the replay
  Clear();
  next_frame_ = next_frame;
  next_step_ = next_step;
  has_last_ = has_last;
  traj_begin_ = traj_begin;
  traj_end_ = traj_end;
  committed_steps_ = steps;
  for (int64_t j = 0; j < n; ++j) Traj(traj_begin + j) = table[static_cast<size_t>(j)];
  for (int64_t id = low; id < next_frame; ++id) std::memcpy(FrameSlot(id), r.ReadRaw(frame_bytes_).data(), frame_bytes_);
  for (int64_t id = first_step; id < next_step; ++id) {
    const size_t slot = static_cast<size_t>(id % step_slots_);
    actions_[slot] = r.ReadI32();
    rewards_[slot] = r.ReadF32();
    for (size_t a = 0; a < A; ++a) mu_[slot * A + a] = r.ReadF32();
  }
}

}  // namespace asyncrl::replay
