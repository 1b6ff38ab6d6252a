#include "asyncrl/replay/transition_replay.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>

#include "asyncrl/util/error.h"

namespace asyncrl::replay {
namespace {

constexpr uint32_t kReplayStateVersion = 1;

uint8_t Quantize(float x) { return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0f, 1.0f) * 255.0f)); }

template <typename T>
void WriteArray(ByteWriter& w, const std::vector<T>& v, size_t n) {
  w.WriteRaw(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(v.data()), n * sizeof(T)));
}

template <typename T>
void ReadArray(ByteReader& r, std::vector<T>& v, size_t n) {
  const auto bytes = r.ReadRaw(n * sizeof(T));
  if (n > 0) std::memcpy(v.data(), bytes.data(), n * sizeof(T));
}

}  // namespace

TransitionReplay::TransitionReplay(const TransitionReplayOptions& options)
    : options_(options), tree_(options.prioritized ? static_cast<size_t>(options.capacity) : 1) {
  ASYNCRL_CHECK(options.frame_size >= 1 && options.stack >= 1 && options.n_step >= 1, "replay frame_size ",
                options.frame_size, " stack ", options.stack, " n_step ", options.n_step);
  if (options.capacity <= static_cast<int64_t>(options.stack) + options.n_step) {
    throw InputError(Format("replay capacity ", options.capacity, " must exceed frame stack ", options.stack,
                            " + n_step ", options.n_step));
  }
  const size_t c = static_cast<size_t>(options.capacity);
  const size_t frames = c * static_cast<size_t>(options.frame_size);
  if (options.quantized) {
    frames_u8_.assign(frames, 0);
  } else {
    frames_f32_.assign(frames, 0.0f);
  }
  actions_.assign(c, 0);
  rewards_.assign(c, 0.0f);
  flags_.assign(c, 0);
  gamma_pow_.resize(static_cast<size_t>(options.n_step) + 1);
  for (size_t k = 0; k < gamma_pow_.size(); ++k) gamma_pow_[k] = std::pow(options.gamma, static_cast<double>(k));
}

bool TransitionReplay::Sampleable(int64_t entry) const {
  if (entry < 0 || entry < Oldest() || entry >= written_) return false;
  const uint8_t f = flags_[Slot(entry)];
  return (f & kAction) && (f & kComplete);
}

void TransitionReplay::Drop(int64_t entry) {
  if (!Sampleable(entry)) return;
  --sampleable_;
  if (options_.prioritized) tree_.Set(Slot(entry), 0.0);
}

void TransitionReplay::Write(std::span<const float> obs, uint8_t flags) {
  ASYNCRL_CHECK_EQ(obs.size(), static_cast<size_t>(obs_size()));
  // the entry that stops being sampleable once this one is written: its oldest frame is
  // about to be overwritten (with stack 1, it is the overwritten entry itself)
  Drop(Oldest());
  const size_t s = Slot(written_);
  const size_t fs = static_cast<size_t>(options_.frame_size);
  const float* newest = obs.data() + obs.size() - fs;
  if (options_.quantized) {
    uint8_t* dst = frames_u8_.data() + s * fs;
    for (size_t i = 0; i < fs; ++i) dst[i] = Quantize(newest[i]);
  } else {
    std::memcpy(frames_f32_.data() + s * fs, newest, fs * sizeof(float));
  }
  actions_[s] = 0;
  rewards_[s] = 0.0f;
  flags_[s] = flags;
  ++written_;
}

void TransitionReplay::Complete(int64_t entry) {
  flags_[Slot(entry)] |= kComplete;
  if (!Sampleable(entry)) return;  // its first frames already gone (a tiny capacity)
  ++sampleable_;
  if (options_.prioritized) tree_.Set(Slot(entry), max_priority_);
}

void TransitionReplay::BeginEpisode(std::span<const float> obs) {
  Write(obs, kFirst);
  episode_start_ = written_ - 1;
  in_episode_ = true;
}

void TransitionReplay::Add(int action, float reward, bool terminated, bool truncated, std::span<const float> next_obs) {
  ASYNCRL_CHECK(in_episode_, "TransitionReplay::Add outside an episode (BeginEpisode first)");
  const size_t cur = Slot(written_ - 1);
  actions_[cur] = action;
  rewards_[cur] = reward;
  flags_[cur] |= kAction | (terminated ? kTerminated : 0) | (truncated ? kTruncated : 0);
  Write(next_obs, 0);
  const int64_t w = written_ - 1;  // the entry just written
  const int64_t n = options_.n_step;
  if (terminated || truncated) {
    // every transition still waiting for steps ends at this episode end
    for (int64_t j = std::max(episode_start_, w - n); j < w; ++j) Complete(j);
    in_episode_ = false;
  } else if (w - n >= episode_start_) {
    Complete(w - n);
  }
}

void TransitionReplay::Observation(int64_t entry, std::span<float> out) const {
  ASYNCRL_CHECK_EQ(out.size(), static_cast<size_t>(obs_size()));
  ASYNCRL_DCHECK(entry >= written_ - options_.capacity && entry < written_);
  const size_t fs = static_cast<size_t>(options_.frame_size);
  int64_t e = entry;
  for (int c = options_.stack - 1; c >= 0; --c) {
    const size_t s = Slot(e);
    float* dst = out.data() + static_cast<size_t>(c) * fs;
    if (options_.quantized) {
      const uint8_t* src = frames_u8_.data() + s * fs;
      for (size_t i = 0; i < fs; ++i) dst[i] = static_cast<float>(src[i]) / 255.0f;  // as env::FrameToObs
    } else {
      std::memcpy(dst, frames_f32_.data() + s * fs, fs * sizeof(float));
    }
    if (!(flags_[s] & kFirst)) --e;  // before the episode's first frame: repeat it
  }
}

int TransitionReplay::Transition(int64_t entry, TransitionBatch& batch, int col) const {
  ASYNCRL_DCHECK(Sampleable(entry));
  const int n = options_.n_step;
  double ret = 0.0;
  int m = n;
  double discount = gamma_pow_[static_cast<size_t>(n)];
  for (int k = 0; k < n; ++k) {
    const size_t s = Slot(entry + k);
    ret += gamma_pow_[static_cast<size_t>(k)] * rewards_[s];
    if (flags_[s] & kTerminated) {
      m = k + 1;
      discount = 0.0;
      break;
    }
    if (flags_[s] & kTruncated) {
      m = k + 1;
      discount = gamma_pow_[static_cast<size_t>(m)];
      break;
    }
  }
  const auto column = [](nn::Matrix& mat, int c) {
    return std::span<float>(mat.col(c).data(), static_cast<size_t>(mat.rows()));
  };
  Observation(entry, column(batch.obs, col));
  Observation(entry + m, column(batch.next_obs, col));
  batch.actions[col] = actions_[Slot(entry)];
  batch.returns[col] = static_cast<float>(ret);
  batch.discounts[col] = static_cast<float>(discount);
  batch.entries[col] = entry;
  return m;
}

namespace {
void SizeBatch(TransitionBatch& b, int obs_size, int batch_size) {
  b.obs.resize(obs_size, batch_size);
  b.next_obs.resize(obs_size, batch_size);
  b.actions.resize(batch_size);
  b.returns.resize(batch_size);
  b.discounts.resize(batch_size);
  b.weights.resize(batch_size);
  b.entries.resize(batch_size);
}
}  // namespace

void TransitionReplay::SampleUniform(int batch_size, Rng& rng, TransitionBatch& batch) const {
  ASYNCRL_CHECK(sampleable_ > 0, "sampling an empty replay");
  SizeBatch(batch, obs_size(), batch_size);
  const int64_t count = std::min(written_, options_.capacity);
  const int64_t lo = written_ - count;
  for (int i = 0; i < batch_size; ++i) {
    // uniform over the stored entries, rejecting those that are not transitions (episode
    // ends, the newest steps, the oldest of a frame stack): uniform over transitions
    int64_t j = lo + static_cast<int64_t>(rng.Below(static_cast<uint64_t>(count)));
    while (!Sampleable(j)) j = lo + static_cast<int64_t>(rng.Below(static_cast<uint64_t>(count)));
    const int m = Transition(j, batch, i);
    if (i == 0) batch.steps = m;
    batch.weights[i] = 1.0f;
  }
}

void TransitionReplay::SamplePrioritized(int batch_size, double beta, Rng& rng, TransitionBatch& batch) const {
  ASYNCRL_CHECK(options_.prioritized, "SamplePrioritized on a uniform replay");
  ASYNCRL_CHECK(sampleable_ > 0, "sampling an empty replay");
  SizeBatch(batch, obs_size(), batch_size);
  const double total = tree_.Total();
  const double segment = total / batch_size;
  const size_t c = static_cast<size_t>(options_.capacity);
  const size_t newest = Slot(written_ - 1);
  double max_w = 0.0;
  for (int i = 0; i < batch_size; ++i) {
    const double u = (i + rng.Uniform()) * segment;
    const size_t s = tree_.Find(u);
    const int64_t j = written_ - 1 - static_cast<int64_t>((newest + c - s) % c);
    ASYNCRL_DCHECK(Sampleable(j));
    const int m = Transition(j, batch, i);
    if (i == 0) batch.steps = m;
    const double p = tree_.Get(s) / total;
    const double w = std::pow(static_cast<double>(sampleable_) * p, -beta);
    batch.weights[i] = static_cast<float>(w);
    max_w = std::max(max_w, w);
  }
  for (int i = 0; i < batch_size; ++i) batch.weights[i] = static_cast<float>(batch.weights[i] / max_w);
}

void TransitionReplay::UpdatePriorities(std::span<const int64_t> entries, std::span<const float> td_errors,
                                        double eps) {
  ASYNCRL_CHECK(options_.prioritized, "UpdatePriorities on a uniform replay");
  ASYNCRL_CHECK_EQ(entries.size(), td_errors.size());
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!Sampleable(entries[i])) continue;
    const double p = std::pow(std::fabs(static_cast<double>(td_errors[i])) + eps, options_.alpha);
    if (!std::isfinite(p)) continue;
    tree_.Set(Slot(entries[i]), p);
    max_priority_ = std::max(max_priority_, p);
  }
}

double TransitionReplay::Priority(int64_t entry) const {
  return options_.prioritized && Sampleable(entry) ? tree_.Get(Slot(entry)) : 0.0;
}

void TransitionReplay::Clear() {
  written_ = 0;
  episode_start_ = 0;
  in_episode_ = false;
  sampleable_ = 0;
  max_priority_ = 1.0;
  std::fill(flags_.begin(), flags_.end(), uint8_t{0});
  tree_.Clear();
}

void TransitionReplay::Save(ByteWriter& w) const {
  static_assert(std::endian::native == std::endian::little, "replay arrays are stored little-endian");
  w.WriteU32(kReplayStateVersion);
  w.WriteI64(options_.capacity);
  w.WriteI32(options_.frame_size);
  w.WriteI32(options_.stack);
  w.WriteBool(options_.quantized);
  w.WriteI32(options_.n_step);
  w.WriteF64(options_.gamma);
  w.WriteBool(options_.prioritized);
  w.WriteF64(options_.alpha);
  w.WriteI64(written_);
  w.WriteI64(episode_start_);
  w.WriteBool(in_episode_);
  w.WriteI64(sampleable_);
  w.WriteF64(max_priority_);
  const size_t count = static_cast<size_t>(std::min(written_, options_.capacity));
  const size_t fs = static_cast<size_t>(options_.frame_size);
  if (options_.quantized) {
    WriteArray(w, frames_u8_, count * fs);
  } else {
    WriteArray(w, frames_f32_, count * fs);
  }
  WriteArray(w, actions_, count);
  WriteArray(w, rewards_, count);
  WriteArray(w, flags_, count);
  if (options_.prioritized) {
    for (size_t s = 0; s < count; ++s) w.WriteF64(tree_.Get(s));
  }
}

void TransitionReplay::Restore(ByteReader& r) {
  const uint32_t version = r.ReadU32();
  if (version != kReplayStateVersion)
    r.Fail(Format("replay state version ", version, ", expected ", kReplayStateVersion));
  TransitionReplayOptions o;
  o.capacity = r.ReadI64();
  o.frame_size = r.ReadI32();
  o.stack = r.ReadI32();
  o.quantized = r.ReadBool();
  o.n_step = r.ReadI32();
  o.gamma = r.ReadF64();
  o.prioritized = r.ReadBool();
  o.alpha = r.ReadF64();
  const TransitionReplayOptions& mine = options_;
  if (o.capacity != mine.capacity || o.frame_size != mine.frame_size || o.stack != mine.stack ||
      o.quantized != mine.quantized || o.n_step != mine.n_step || o.gamma != mine.gamma ||
      o.prioritized != mine.prioritized || o.alpha != mine.alpha) {
    r.Fail(Format("replay of capacity ", o.capacity, ", frame ", o.frame_size, "x", o.stack, ", n_step ", o.n_step,
                  ", prioritized ", o.prioritized, " does not fit this worker's replay (capacity ", mine.capacity,
                  ", frame ", mine.frame_size, "x", mine.stack, ", n_step ", mine.n_step, ", prioritized ",
                  mine.prioritized, ", or another gamma / alpha)"));
  }
  const int64_t written = r.ReadI64();
  const int64_t episode_start = r.ReadI64();
  const bool in_episode = r.ReadBool();
  const int64_t sampleable = r.ReadI64();
  const double max_priority = r.ReadF64();
  if (written < 0 || episode_start < 0 || (written > 0 && episode_start >= written) || sampleable < 0 ||
      sampleable > std::min(written, o.capacity) || !(max_priority > 0.0) || !std::isfinite(max_priority)) {
    r.Fail(Format("implausible replay counters: written ", written, ", episode start ", episode_start, ", sampleable ",
                  sampleable, ", max priority ", max_priority));
  }
  const size_t count = static_cast<size_t>(std::min(written, o.capacity));
  const size_t fs = static_cast<size_t>(o.frame_size);
  const size_t frame_bytes = count * fs * (o.quantized ? 1 : 4);
  const size_t need = frame_bytes + count * (4 + 4 + 1) + (o.prioritized ? count * 8 : 0);
  if (need > r.remaining()) r.Fail(Format("replay needs ", need, " bytes, ", r.remaining(), " are left"));
  // decoded: now change the replay
  Clear();
  if (o.quantized) {
    ReadArray(r, frames_u8_, count * fs);
  } else {
    ReadArray(r, frames_f32_, count * fs);
  }
  ReadArray(r, actions_, count);
  ReadArray(r, rewards_, count);
  ReadArray(r, flags_, count);
  written_ = written;
  episode_start_ = episode_start;
  in_episode_ = in_episode;
  max_priority_ = max_priority;
  if (o.prioritized) {
    std::vector<double> leaves(static_cast<size_t>(o.capacity), 0.0);
    for (size_t s = 0; s < count; ++s) {
      leaves[s] = r.ReadF64();
      if (!std::isfinite(leaves[s]) || leaves[s] < 0.0) r.Fail(Format("replay priority ", leaves[s], " at slot ", s));
    }
    tree_.Assign(leaves);
  }
  // the count is checked against the flags, not trusted
  int64_t counted = 0;
  for (int64_t j = written_ - static_cast<int64_t>(count); j < written_; ++j) counted += Sampleable(j) ? 1 : 0;
  if (counted != sampleable) {
    const int64_t saved = sampleable;
    Clear();
    r.Fail(Format("replay says ", saved, " sampleable transitions, its entries hold ", counted));
  }
  sampleable_ = sampleable;
  if (o.prioritized) {
    for (int64_t j = written_ - static_cast<int64_t>(count); j < written_; ++j) {
      if ((tree_.Get(Slot(j)) > 0.0) != Sampleable(j)) {
        Clear();
        r.Fail(Format("replay priority of entry ", j, " does not match its flags"));
      }
    }
  }
}

}  // namespace asyncrl::replay
