#include "asyncrl/env/pixels.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "asyncrl/env/guard.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "common.h"

namespace asyncrl::env {

namespace {

constexpr int kMaxSize = 1024;
constexpr int kMaxStack = 64;

std::string Layer(const char* name, const Env& inner) { return std::string(name) + "(" + inner.spec().id + ")"; }

// frames in state payloads: i32 rows, i32 cols, i32 type, then the bytes
void WriteMat(ByteWriter& w, const cv::Mat& m) {
  ASYNCRL_CHECK(m.empty() || m.isContinuous());
  w.WriteI32(m.rows);
  w.WriteI32(m.cols);
  w.WriteI32(m.empty() ? -1 : m.type());
  if (!m.empty()) w.WriteRaw({m.data, m.total() * m.elemSize()});
}

// A frame read back; `type` is the required type (an empty frame is always accepted).
cv::Mat ReadMat(ByteReader& r, int type, const char* what) {
  const int rows = r.ReadI32();
  const int cols = r.ReadI32();
  const int found = r.ReadI32();
  if (rows == 0 && cols == 0 && found == -1) return cv::Mat();
  if (found != type) r.Fail(Format(what, ": pixel type ", found, ", expected ", type));
  if (rows < 1 || cols < 1 || rows > 1 << 15 || cols > 1 << 15) {
    r.Fail(Format(what, ": bad size ", rows, "x", cols));
  }
  cv::Mat m(rows, cols, type);
  const std::span<const uint8_t> data = r.ReadRaw(m.total() * m.elemSize());
  std::copy(data.begin(), data.end(), m.data);
  return m;
}

void CheckRender(const cv::Mat& rgb, const Env& env) {
  if (rgb.type() != CV_8UC3 || rgb.empty()) [[unlikely]] {
    throw InternalError(Format(env.spec().id, ": Render gave a ", rgb.cols, "x", rgb.rows, " image of type ",
                               rgb.type(), ", pixel wrappers need RGB CV_8UC3"));
  }
}

// The action space contains `a` (Box: the right number of values, within bounds).
bool InSpace(const Space& space, const Action& a) {
  if (space.discrete()) return a.index >= 0 && a.index < space.n;
  return space.Contains(a.values);
}

}  // namespace

// --- frames -------------------------------------------------------------------------

void FrameToObs(const cv::Mat& frame, std::span<float> obs) {
  ASYNCRL_DCHECK(frame.type() == CV_8UC1 && frame.isContinuous());
  ASYNCRL_DCHECK(obs.size() == frame.total());
  const uint8_t* p = frame.data;
  const std::size_t n = obs.size();
  for (std::size_t i = 0; i < n; ++i) obs[i] = static_cast<float>(p[i]) / 255.0f;
}

// The weights of one axis, src_size -> dst_size (<= src_size), as OpenCV's
// computeResizeAreaTab makes them: for each destination pixel, a partly covered first
// source pixel, the fully covered ones, a partly covered last one, each weighted by its
// covered length over the cell's.
void AreaResizer::Prepare(int src_size, int dst_size, Axis& axis) {
  const double scale = 1.0 / (static_cast<double>(dst_size) / src_size);  // as cv::resize computes it
  axis.begin.clear();
  axis.src.clear();
  axis.weight.clear();
  auto add = [&](int s, double w) {
    axis.src.push_back(s);
    axis.weight.push_back(static_cast<float>(w));
  };
  for (int d = 0; d < dst_size; ++d) {
    axis.begin.push_back(static_cast<int>(axis.src.size()));
    const double f1 = d * scale, f2 = f1 + scale;
    const double cell = std::min(scale, src_size - f1);
    int s2 = static_cast<int>(std::floor(f2));
    int s1 = static_cast<int>(std::ceil(f1));
    s2 = std::min(s2, src_size - 1);
    s1 = std::min(s1, s2);
    if (s1 - f1 > 1e-3) add(s1 - 1, (s1 - f1) / cell);
    for (int s = s1; s < s2; ++s) add(s, 1.0 / cell);
    if (f2 - s2 > 1e-3) add(s2, std::min(std::min(f2 - s2, 1.0), cell) / cell);
    ASYNCRL_CHECK(static_cast<int>(axis.src.size()) > axis.begin.back(), "no source pixel for ", d);
  }
  axis.begin.push_back(static_cast<int>(axis.src.size()));
}

void AreaResizer::Run(const cv::Mat& src, cv::Mat& dst, cv::Size size) {
  ASYNCRL_CHECK(src.type() == CV_8UC1 && !src.empty(), "AreaResizer needs a CV_8UC1 image, got type ", src.type());
  ASYNCRL_CHECK(size.width >= 1 && size.height >= 1);
  ASYNCRL_CHECK(src.data != dst.data, "AreaResizer cannot resize in place");
  if (size.width > src.cols || size.height > src.rows) {
    cv::resize(src, dst, size, 0.0, 0.0, cv::INTER_AREA);
    return;
  }
  if (src.size() != src_size_ || size != dst_size_) {
    Prepare(src.cols, size.width, x_);
    Prepare(src.rows, size.height, y_);
    rows_.create(size.height, src.cols, CV_32F);
    columns_.create(src.cols, size.height, CV_32F);
    out_t_.create(size.width, size.height, CV_32F);
    src_size_ = src.size();
    dst_size_ = size;
  }
  // vertically: destination row dy is the weighted sum of the source rows under it
  const int width = src.cols;
  for (int dy = 0; dy < size.height; ++dy) {
    float* v = rows_.ptr<float>(dy);
    for (int k = y_.begin[dy]; k < y_.begin[dy + 1]; ++k) {
      const uint8_t* s = src.ptr<uint8_t>(y_.src[k]);
      const float w = y_.weight[k];
      if (k == y_.begin[dy]) {
        for (int x = 0; x < width; ++x) v[x] = w * s[x];
      } else {
        for (int x = 0; x < width; ++x) v[x] += w * s[x];
      }
    }
  }
  // horizontally, on the transpose, so that a source column is a contiguous row
  cv::transpose(rows_, columns_);
  const int height = size.height;
  for (int dx = 0; dx < size.width; ++dx) {
    float* o = out_t_.ptr<float>(dx);
    for (int k = x_.begin[dx]; k < x_.begin[dx + 1]; ++k) {
      const float* c = columns_.ptr<float>(x_.src[k]);
      const float w = x_.weight[k];
      if (k == x_.begin[dx]) {
        for (int y = 0; y < height; ++y) o[y] = w * c[y];
      } else {
        for (int y = 0; y < height; ++y) o[y] += w * c[y];
      }
    }
  }
  dst.create(size, CV_8UC1);
  for (int dy = 0; dy < height; ++dy) {
    uint8_t* d = dst.ptr<uint8_t>(dy);
    for (int dx = 0; dx < size.width; ++dx) d[dx] = cv::saturate_cast<uint8_t>(out_t_.at<float>(dx, dy));
  }
}

void FramePreprocessor::Run(const cv::Mat& rgb, cv::Mat& out) {
  cv::cvtColor(rgb, gray_, cv::COLOR_RGB2GRAY);
  resizer_.Run(gray_, out, cv::Size(size_, size_));
}

// --- StickyActions ------------------------------------------------------------------

StickyActions::StickyActions(std::unique_ptr<Env> inner, double repeat_probability)
    : Wrapper(std::move(inner)), p_(repeat_probability) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (!(p_ >= 0.0 && p_ < 1.0)) {
    throw InputError(Format("sticky action probability must be in [0, 1), got ", p_));
  }
  state_name_ = Layer("StickyActions", *inner_);
  rng_.Seed(detail::EnvSeed(0, state_name_));
  if (!inner_->action_space().discrete()) {
    previous_values_.resize(static_cast<std::size_t>(inner_->action_space().Size()));
  }
}

void StickyActions::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  if (seed) rng_.Seed(detail::EnvSeed(*seed, state_name_));
  has_previous_ = false;
  last_repeated_ = false;
}

StepResult StickyActions::Step(const Action& action, std::span<float> obs) {
  const Space& space = inner_->action_space();
  // a requested action that is not executed is still checked (Box values: by the inner
  // env when they are executed)
  if (space.discrete()) {
    detail::CheckedDiscreteAction(action, space.n, *this);
  } else if (action.values.size() != previous_values_.size()) [[unlikely]] {
    throw InputError(Format("action has ", action.values.size(), " values, the action space ", space.ToString(), " of ",
                            spec().id, " needs ", previous_values_.size()));
  }
  const Rng::State before = rng_.state();
  const bool repeat = rng_.Uniform() < p_ && has_previous_;
  Action executed = action;
  if (repeat) {
    executed.index = previous_index_;
    if (!space.discrete()) executed.values = previous_values_;
  }
  StepResult r;
  try {
    r = inner_->Step(executed, obs);
  } catch (...) {
    rng_.set_state(before);  // a failed step leaves no trace
    throw;
  }
  if (!repeat) {
    previous_index_ = action.index;
    if (!space.discrete()) std::copy(action.values.begin(), action.values.end(), previous_values_.begin());
  }
  has_previous_ = true;
  last_repeated_ = repeat;
  return r;
}

std::vector<uint8_t> StickyActions::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteF64(p_);
  WriteRng(p, rng_);
  p.WriteBool(has_previous_);
  p.WriteI32(previous_index_);
  p.WriteU64(previous_values_.size());
  for (float v : previous_values_) p.WriteF32(v);
  p.WriteBool(last_repeated_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void StickyActions::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const double p = r.ReadF64();
  if (p != p_) r.Fail(Format("the state has sticky probability ", p, ", this env ", p_));
  const Rng::State rng = ReadRng(r);
  const bool has_previous = r.ReadBool();
  const int previous_index = r.ReadI32();
  const uint64_t n = r.ReadU64();
  if (n != previous_values_.size()) r.Fail(Format(n, " action values, expected ", previous_values_.size()));
  std::vector<float> previous_values(n);
  for (float& v : previous_values) v = r.ReadF32();
  const bool last_repeated = r.ReadBool();
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  rng_.set_state(rng);
  has_previous_ = has_previous;
  previous_index_ = previous_index;
  previous_values_ = std::move(previous_values);
  last_repeated_ = last_repeated;
}

// --- NoopReset ----------------------------------------------------------------------

NoopReset::NoopReset(std::unique_ptr<Env> inner, int noop_max, const Action& noop)
    : Wrapper(std::move(inner)), noop_max_(noop_max) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (noop_max_ < 1) throw InputError(Format("noop_max of ", inner_->spec().id, " must be >= 1, got ", noop_max_));
  if (!InSpace(inner_->action_space(), noop)) {
    throw InputError(Format("the no-op action is not in the action space ", inner_->action_space().ToString(), " of ",
                            inner_->spec().id));
  }
  noop_index_ = noop.index;
  noop_values_.assign(noop.values.begin(), noop.values.end());
  state_name_ = Layer("NoopReset", *inner_);
  rng_.Seed(detail::EnvSeed(0, state_name_));
}

void NoopReset::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  if (seed) rng_.Seed(detail::EnvSeed(*seed, state_name_));
  const int noops = 1 + static_cast<int>(rng_.Below(static_cast<uint64_t>(noop_max_)));
  Action noop;
  noop.index = noop_index_;
  noop.values = noop_values_;
  for (int i = 0; i < noops; ++i) {
    if (inner_->Step(noop, obs).done()) inner_->Reset(std::nullopt, obs);
  }
  last_noops_ = noops;
}

std::vector<uint8_t> NoopReset::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteI32(noop_max_);
  WriteRng(p, rng_);
  p.WriteI32(last_noops_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void NoopReset::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const int noop_max = r.ReadI32();
  if (noop_max != noop_max_) r.Fail(Format("the state has noop_max ", noop_max, ", this env ", noop_max_));
  const Rng::State rng = ReadRng(r);
  const int last_noops = r.ReadI32();
  if (last_noops < 0 || last_noops > noop_max) r.Fail(Format("last no-op count ", last_noops, " out of range"));
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  rng_.set_state(rng);
  last_noops_ = last_noops;
}

// --- ActionRepeat -------------------------------------------------------------------

ActionRepeat::ActionRepeat(std::unique_ptr<Env> inner, int repeat, bool max_pool)
    : Wrapper(std::move(inner)), repeat_(repeat), max_pool_(max_pool) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (repeat_ < 1) throw InputError(Format("action repeat of ", inner_->spec().id, " must be >= 1, got ", repeat_));
  state_name_ = Layer("ActionRepeat", *inner_);
}

void ActionRepeat::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  if (max_pool_) {
    inner_->RenderObservationInto(raw_[1]);
    pooled_ = 1;
  }
}

StepResult ActionRepeat::Step(const Action& action, std::span<float> obs) {
  StepResult total;
  for (int i = 0; i < repeat_; ++i) {
    const StepResult r = inner_->Step(action, obs);
    total.reward += r.reward;
    total.terminated = r.terminated;
    total.truncated = r.truncated;
    const bool last = i == repeat_ - 1 || r.done();
    if (max_pool_) {
      if (last) {
        inner_->RenderObservationInto(raw_[1]);
        pooled_ = i == repeat_ - 1 && repeat_ >= 2 ? 2 : 1;
      } else if (i == repeat_ - 2) {
        inner_->RenderObservationInto(raw_[0]);
      }
    }
    if (last) break;
  }
  return total;
}

void ActionRepeat::RenderObservationInto(cv::Mat& out) const {
  if (!max_pool_ || pooled_ == 0) {
    inner_->RenderObservationInto(out);
  } else if (pooled_ == 1) {
    raw_[1].copyTo(out);
  } else {
    cv::max(raw_[0], raw_[1], out);
  }
}

std::vector<uint8_t> ActionRepeat::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteI32(repeat_);
  p.WriteBool(max_pool_);
  // the pooled frame alone: it is all that Render and the next Step depend on
  p.WriteBool(max_pool_ && pooled_ > 0);
  if (max_pool_ && pooled_ > 0) {
    cv::Mat pooled;
    RenderObservationInto(pooled);
    WriteMat(p, pooled);
  }
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void ActionRepeat::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const int repeat = r.ReadI32();
  const bool max_pool = r.ReadBool();
  if (repeat != repeat_ || max_pool != max_pool_) {
    r.Fail(Format("the state has repeat ", repeat, " max_pool ", max_pool, ", this env ", repeat_, " ", max_pool_));
  }
  const bool has_frame = r.ReadBool();
  cv::Mat frame;
  if (has_frame) {
    if (!max_pool_) r.Fail("a pooled frame without max_pool");
    frame = ReadMat(r, CV_8UC3, "pooled frame");
    if (frame.empty()) r.Fail("empty pooled frame");
  }
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  if (has_frame) {
    frame.copyTo(raw_[1]);
    pooled_ = 1;
  } else {
    pooled_ = 0;
  }
}

// --- PixelObservation ---------------------------------------------------------------

PixelObservation::PixelObservation(std::unique_ptr<Env> inner, int size)
    : Wrapper(std::move(inner)), size_(size), preprocessor_(size) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (size_ < 1 || size_ > kMaxSize) {
    throw InputError(Format("pixel size of ", inner_->spec().id, " must be in [1, ", kMaxSize, "], got ", size_));
  }
  spec_ = inner_->spec();
  spec_.id = "Pixels(" + spec_.id + ")";
  const std::size_t n = static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_);
  observation_space_ = Space::Box({1, size_, size_}, std::vector<float>(n, 0.0f), std::vector<float>(n, 1.0f));
  inner_obs_.resize(static_cast<std::size_t>(inner_->observation_space().Size()));
  frame_.create(size_, size_, CV_8UC1);
  frame_.setTo(0);
}

void PixelObservation::Capture() {
  inner_->RenderObservationInto(rgb_);
  CheckRender(rgb_, *this);
  preprocessor_.Run(rgb_, frame_);
}

void PixelObservation::ResetFrame(std::optional<uint64_t> seed) {
  inner_->Reset(seed, inner_obs_);
  Capture();
}

StepResult PixelObservation::StepFrame(const Action& action) {
  const StepResult r = inner_->Step(action, inner_obs_);
  Capture();
  return r;
}

void PixelObservation::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, frame_.total(), *this);
  ResetFrame(seed);
  FrameToObs(frame_, obs);
}

StepResult PixelObservation::Step(const Action& action, std::span<float> obs) {
  detail::CheckObsBuffer(obs, frame_.total(), *this);
  const StepResult r = StepFrame(action);
  FrameToObs(frame_, obs);
  return r;
}

std::vector<uint8_t> PixelObservation::SaveState() const {
  StateWriter w(spec_.id, kStateVersion);
  ByteWriter& p = w.payload();
  WriteMat(p, frame_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void PixelObservation::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, spec_.id, kStateVersion);
  const cv::Mat frame = ReadMat(r, CV_8UC1, "frame");
  if (frame.rows != size_ || frame.cols != size_) {
    r.Fail(Format("the state has ", frame.cols, "x", frame.rows, " frames, this env ", size_, "x", size_));
  }
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  frame.copyTo(frame_);
}

// --- FrameStack ---------------------------------------------------------------------

FrameStack::FrameStack(std::unique_ptr<PixelObservation> inner, int stack) : Wrapper(std::move(inner)), pixels_(static_cast<PixelObservation*>(inner_.get())), stack_(stack) {
  ASYNCRL_CHECK(pixels_ != nullptr);
  if (stack_ < 1 || stack_ > kMaxStack) {
    throw InputError(Format("frame stack of ", inner_->spec().id, " must be in [1, ", kMaxStack, "], got ", stack_));
  }
  size_ = pixels_->size();
  state_name_ = Layer("FrameStack", *inner_);
  const std::size_t n = static_cast<std::size_t>(stack_) * static_cast<std::size_t>(size_) * size_;
  observation_space_ = Space::Box({stack_, size_, size_}, std::vector<float>(n, 0.0f), std::vector<float>(n, 1.0f));
  frames_.create(stack_ * size_, size_, CV_8UC1);
  frames_.setTo(0);
}

cv::Mat FrameStack::frame(int i) const {
  ASYNCRL_CHECK(i >= 0 && i < stack_, "frame ", i, " of a stack of ", stack_);
  const int slot = (newest_ + 1 + i) % stack_;
  return frames_.rowRange(slot * size_, (slot + 1) * size_);
}

void FrameStack::Push() {
  newest_ = (newest_ + 1) % stack_;
  pixels_->frame().copyTo(frames_.rowRange(newest_ * size_, (newest_ + 1) * size_));
}

void FrameStack::WriteObs(std::span<float> obs) const {
  const std::size_t plane = static_cast<std::size_t>(size_) * static_cast<std::size_t>(size_);
  for (int i = 0; i < stack_; ++i) {
    // a slot is whole rows of a continuous Mat, so itself continuous
    FrameToObs(frame(i), obs.subspan(static_cast<std::size_t>(i) * plane, plane));
  }
}

void FrameStack::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, frames_.total(), *this);
  pixels_->ResetFrame(seed);
  for (int i = 0; i < stack_; ++i) Push();
  WriteObs(obs);
}

StepResult FrameStack::Step(const Action& action, std::span<float> obs) {
  detail::CheckObsBuffer(obs, frames_.total(), *this);
  const StepResult r = pixels_->StepFrame(action);
  Push();
  WriteObs(obs);
  return r;
}

std::vector<uint8_t> FrameStack::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteI32(stack_);
  p.WriteI32(newest_);
  WriteMat(p, frames_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void FrameStack::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const int stack = r.ReadI32();
  if (stack != stack_) r.Fail(Format("the state stacks ", stack, " frames, this env ", stack_));
  const int newest = r.ReadI32();
  if (newest < 0 || newest >= stack_) r.Fail(Format("newest slot ", newest, " outside [0, ", stack_, ")"));
  const cv::Mat frames = ReadMat(r, CV_8UC1, "frame stack");
  if (frames.rows != frames_.rows || frames.cols != frames_.cols) {
    r.Fail(Format("the state has a ", frames.cols, "x", frames.rows, " stack, this env ", frames_.cols, "x",
                  frames_.rows));
  }
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  frames.copyTo(frames_);
  newest_ = newest;
}

// --- ClipReward ---------------------------------------------------------------------

ClipReward::ClipReward(std::unique_ptr<Env> inner, bool sign, double scale)
    : Wrapper(std::move(inner)), sign_(sign), scale_(scale) {
  ASYNCRL_CHECK(inner_ != nullptr);
  if (!(scale_ > 0.0 && std::isfinite(scale_))) {
    throw InputError(Format("reward scale of ", inner_->spec().id, " must be finite and > 0, got ", scale_));
  }
  state_name_ = Layer("ClipReward", *inner_);
}

void ClipReward::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  inner_->Reset(seed, obs);
  last_raw_reward_ = 0.0;
}

StepResult ClipReward::Step(const Action& action, std::span<float> obs) {
  StepResult r = inner_->Step(action, obs);
  last_raw_reward_ = r.reward;
  // NaN clips to 0 here; last_raw_reward keeps it visible
  if (sign_) r.reward = r.reward > 0.0 ? 1.0 : (r.reward < 0.0 ? -1.0 : 0.0);
  r.reward *= scale_;
  return r;
}

std::vector<uint8_t> ClipReward::SaveState() const {
  StateWriter w(state_name_, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteF64(last_raw_reward_);
  p.WriteBlob(inner_->SaveState());
  return w.Finish();
}

void ClipReward::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, state_name_, kStateVersion);
  const double last_raw_reward = r.ReadF64();
  const std::span<const uint8_t> inner = r.ReadBlob();
  r.ExpectEnd();
  inner_->RestoreState(inner);
  last_raw_reward_ = last_raw_reward;
}

double RawReward(const Env& env, const StepResult& result) {
  // a worker's env is its GuardedEnv around the chain that MakeEnv built: look inside it
  const Env* outer = &env;
  if (const auto* guard = dynamic_cast<const GuardedEnv*>(outer)) outer = &guard->inner();
  if (const auto* clip = dynamic_cast<const ClipReward*>(outer)) return clip->last_raw_reward();
  return result.reward;
}

// --- the builder --------------------------------------------------------------------

std::optional<Action> NoopActionOf(const std::string& id) {
  // the registry keeps each spec for the life of the process: noop_values stays valid
  static std::mutex mutex;
  static std::map<std::string, std::vector<float>> values;  // guarded by mutex
  const EnvSpec spec = SpecOf(id);
  if (!spec.has_noop) return std::nullopt;
  Action a;
  a.index = spec.noop_index;
  if (!spec.noop_values.empty()) {
    std::lock_guard lock(mutex);
    auto it = values.try_emplace(id, spec.noop_values).first;
    a.values = it->second;
  }
  return a;
}

std::unique_ptr<Env> MakePixelEnv(const std::string& id, const PixelOptions& o) {
  auto field = [](const char* name, const auto& value, const char* expected) {
    throw InputError(Format("pixel option ", name, " must be ", expected, ", got ", value));
  };
  if (o.size < 1 || o.size > kMaxSize) field("size", o.size, "in [1, 1024]");
  if (o.action_repeat < 1) field("action_repeat", o.action_repeat, ">= 1 (1: off)");
  if (o.frame_stack < 1 || o.frame_stack > kMaxStack) field("frame_stack", o.frame_stack, "in [1, 64] (1: off)");
  if (o.noop_max < 0) field("noop_max", o.noop_max, ">= 0 (0: off)");
  if (!(o.sticky_actions >= 0.0 && o.sticky_actions < 1.0)) {
    field("sticky_actions", o.sticky_actions, "in [0, 1) (0: off)");
  }
  if (o.max_episode_steps < 0) field("max_episode_steps", o.max_episode_steps, ">= 0 (0: the registered default)");
  if (!(o.reward_scale > 0.0 && std::isfinite(o.reward_scale))) {
    field("reward_scale", o.reward_scale, "finite and > 0 (1: off)");
  }

  std::unique_ptr<Env> env = Make(id, o.max_episode_steps);
  if (o.sticky_actions > 0.0) env = std::make_unique<StickyActions>(std::move(env), o.sticky_actions);
  if (o.noop_max > 0) {
    if (const std::optional<Action> noop = NoopActionOf(id)) {
      env = std::make_unique<NoopReset>(std::move(env), o.noop_max, *noop);
    }
  }
  if (o.action_repeat > 1) env = std::make_unique<ActionRepeat>(std::move(env), o.action_repeat, o.max_pool);
  auto pixels = std::make_unique<PixelObservation>(std::move(env), o.size);
  if (o.frame_stack > 1) {
    env = std::make_unique<FrameStack>(std::move(pixels), o.frame_stack);
  } else {
    env = std::move(pixels);
  }
  if (o.clip_reward || o.reward_scale != 1.0) {
    env = std::make_unique<ClipReward>(std::move(env), o.clip_reward, o.reward_scale);
  }
  return env;
}

}  // namespace asyncrl::env
