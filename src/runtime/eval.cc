#include "asyncrl/runtime/eval.h"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "asyncrl/algo/categorical.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/plugin.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/io/video.h"
#include "asyncrl/runtime/factory.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

// Seed streams of evaluation, apart from the trainer's (1, 1000 + i, 100000 + i).
constexpr uint64_t kStreamEvalEnv = 1'000'000'000;
constexpr uint64_t kStreamEvalPolicy = 7;  // of an episode's seed: its action RNG

bool IsQHead(nn::HeadKind h) { return h == nn::HeadKind::kQ || h == nn::HeadKind::kDuelingQ; }

std::vector<float> ReadParams(const io::Checkpoint& c, const std::string& what) {
  static_assert(std::endian::native == std::endian::little, "checkpoints store little-endian floats");
  const std::vector<uint8_t>& bytes = c.Section("params", what);
  if (bytes.size() != c.header.num_params * sizeof(float)) {
    throw InputError(Format(what, ": the params section has ", bytes.size() / sizeof(float),
                            " floats, its header says ", c.header.num_params));
  }
  std::vector<float> params(c.header.num_params);
  std::memcpy(params.data(), bytes.data(), bytes.size());
  return params;
}

std::string FormatReturn(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f", v);
  return buf;
}

// The caption of a video frame, white on a darkened box in the top left corner.
void DrawCaption(cv::Mat& rgb, const std::string& line1, const std::string& line2) {
  constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
  const double scale = std::clamp(rgb.cols / 1000.0, 0.35, 0.8);
  int baseline = 0;
  const cv::Size a = cv::getTextSize(line1, kFont, scale, 1, &baseline);
  const cv::Size b = cv::getTextSize(line2, kFont, scale, 1, &baseline);
  const int pad = 6, gap = 6;
  const cv::Rect box(0, 0, std::min(rgb.cols, std::max(a.width, b.width) + 2 * pad),
                     std::min(rgb.rows, a.height + b.height + gap + 2 * pad + baseline));
  cv::Mat roi = rgb(box);
  roi.convertTo(roi, -1, 0.35, 0.0);
  const cv::Scalar white(255, 255, 255);
  cv::putText(rgb, line1, {pad, pad + a.height}, kFont, scale, white, 1, cv::LINE_AA);
  cv::putText(rgb, line2, {pad, pad + a.height + gap + b.height}, kFont, scale, white, 1, cv::LINE_AA);
}

}  // namespace

const char* EvalModeName(EvalMode mode) {
  switch (mode) {
    case EvalMode::kGreedy:
      return "greedy";
    case EvalMode::kSample:
      return "sample";
    case EvalMode::kRandom:
      return "random";
  }
  return "greedy";
}

void ValidateEvalOptions(const EvalOptions& o) {
  if (o.episodes < 1) throw InputError(Format("--episodes must be at least 1, got ", o.episodes));
  if (!(o.epsilon >= 0.0 && o.epsilon <= 1.0)) throw InputError(Format("--epsilon must be in [0, 1], got ", o.epsilon));
  if (o.noop_max < -1 || o.noop_max > 1000)
    throw InputError(Format("--noop-max must be in [0, 1000], got ", o.noop_max));
  if (o.video_episodes < 1) throw InputError(Format("--video-episodes must be at least 1, got ", o.video_episodes));
  if (!(o.fps >= 0.0 && o.fps <= 1000.0)) throw InputError(Format("--fps must be in (0, 1000], got ", o.fps));
  if (!o.codec.empty() && o.codec.size() != 4) {
    throw InputError("--codec '" + o.codec + "': a codec is a FOURCC of four characters, e.g. avc1, mp4v, MJPG");
  }
  if (!o.video_path.empty()) io::CodecsFor(o.video_path);  // a known extension
}

uint64_t EvalEpisodeSeed(uint64_t seed, int episode) {
  return DeriveSeed(seed, kStreamEvalEnv + static_cast<uint64_t>(episode));
}

double DefaultFps(const io::Config& config) {
  double fps = env::SpecOf(config.env.id).render_fps;
  if (config.env.pixels && config.env.action_repeat > 1) fps /= config.env.action_repeat;
  return fps;
}

EvalStats Summarise(const std::vector<EpisodeOutcome>& episodes) {
  EvalStats s;
  if (episodes.empty()) return s;
  const double n = static_cast<double>(episodes.size());
  s.min = s.max = episodes[0].ret;
  double length = 0.0;
  for (const auto& e : episodes) {
    s.mean += e.ret;
    s.min = std::min(s.min, e.ret);
    s.max = std::max(s.max, e.ret);
    length += static_cast<double>(e.length);
  }
  s.mean /= n;
  double var = 0.0;
  for (const auto& e : episodes) var += (e.ret - s.mean) * (e.ret - s.mean);
  s.std = std::sqrt(var / n);
  s.mean_length = length / n;
  return s;
}

Policy LoadPolicy(const std::string& target) {
  std::error_code ec;
  const fs::path p(target);
  if (!fs::exists(p, ec)) {
    throw InputError("'" + target + "' does not exist (expected a run directory or a checkpoint file)");
  }
  Policy policy;
  io::Checkpoint c;
  if (fs::is_directory(p, ec)) {
    fs::path dir = p / "checkpoints";
    if (fs::is_directory(dir, ec)) {
      policy.run_dir = target;
    } else if (!io::ListCheckpoints(target).empty()) {
      dir = p;  // the checkpoints/ folder itself
    } else {
      throw InputError("run directory '" + target + "' has no checkpoints/ (has it been trained?)");
    }
    c = io::LoadNewestCheckpoint(dir.string(), &policy.checkpoint_path, &policy.skipped);
  } else {
    policy.checkpoint_path = target;
    c = io::ReadCheckpointFile(target);
  }
  const std::string what = "checkpoint " + policy.checkpoint_path;
  policy.config = io::ParseConfig(c.header.config_yaml, what + " (config)");
  // the envs of the plugins the run trained with, before anything looks its id up
  try {
    env::LoadPlugins(policy.config.env.plugins);
  } catch (const InputError& e) {
    throw InputError(what + " (config) env.plugins: " + e.what());
  }
  try {
    ConfigureAleFor(policy.config);  // the ROM of an ALE run
  } catch (const InputError& e) {
    throw InputError(what + " (config): " + e.what());
  }
  policy.params = ReadParams(c, what);
  policy.header = c.header;
  return policy;
}

Evaluator::Evaluator(const io::Config& config) : config_(config) {
  const std::unique_ptr<env::Env> env = MakeEnv(config);
  action_space_ = env->action_space();
  obs_shape_ = nn::Shape{env->observation_space().shape};
  model_ = std::make_unique<nn::Model>(MakeModelSpec(config, action_space_), obs_shape_,
                                       action_space_.discrete() ? action_space_.n : action_space_.Size());
}

Evaluator::~Evaluator() = default;

namespace {

// What summary lines and eval.json say the policy was.
std::string DescribePolicy(const EvalOptions& options, nn::HeadKind head, int noop_max, bool has_noop,
                           const std::string& env_id) {
  const bool gaussian = head == nn::HeadKind::kGaussianValue;
  std::string policy;
  switch (options.mode) {
    case EvalMode::kGreedy:
      policy = gaussian ? "greedy: the mean of pi, clipped to the action box"
                        : (IsQHead(head) ? "greedy: argmax of Q" : "greedy: argmax of pi");
      break;
    case EvalMode::kSample:
      policy = gaussian ? "sampled from pi (Gaussian), clipped to the action box" : "sampled from pi";
      break;
    case EvalMode::kRandom:
      policy = "uniformly random actions (no model)";
      break;
  }
  if (options.epsilon > 0.0 && options.mode != EvalMode::kRandom) {
    policy += Format(", a random action with probability ", options.epsilon);
  }
  policy += noop_max > 0 ? Format("; up to ", noop_max, " no-op starts") : std::string("; no no-op starts");
  if (options.noop_max > 0 && !has_noop) policy += " (" + env_id + " has no no-op action)";
  return policy;
}

// The action of one step: random (no model, or epsilon), greedy or sampled from the
// network's output `out` (logits, Q-values, or a Gaussian's means and log-stds).
class ActionChooser {
 public:
  ActionChooser(const EvalOptions& options, const env::Space& space, int num_actions, bool use_model)
      : options_(options),
        space_(space),
        num_actions_(num_actions),
        use_model_(use_model),
        values_(space.discrete() ? 0 : static_cast<size_t>(num_actions)),
        weights_(space.discrete() ? static_cast<size_t>(num_actions) : 0) {}

  env::Action Choose(const nn::MatrixMap* out, Rng& rng) {
    env::Action act;
    const bool random = !use_model_ || (options_.epsilon > 0.0 && rng.Uniform() < options_.epsilon);
    if (space_.discrete()) {
      if (random) {
        act.index = static_cast<int>(rng.Below(static_cast<uint64_t>(space_.n)));
      } else if (options_.mode == EvalMode::kGreedy) {
        const float* z = out->data();
        act.index = static_cast<int>(std::max_element(z, z + num_actions_) - z);
      } else {  // softmax sample of the logits
        const double total = algo::SoftmaxWeights(out->data(), num_actions_, weights_.data());
        act.index = algo::SampleCategorical(weights_.data(), num_actions_, rng.Uniform() * total);
      }
      return act;
    }
    for (int a = 0; a < num_actions_; ++a) {
      float v;
      if (random) {
        v = static_cast<float>(rng.Uniform(space_.low[a], space_.high[a]));
      } else {
        const float mean = (*out)(a, 0);
        v = options_.mode == EvalMode::kGreedy
                ? mean
                : mean + std::exp((*out)(num_actions_ + a, 0)) * static_cast<float>(rng.Normal());
      }
      values_[a] = std::clamp(v, space_.low[a], space_.high[a]);
    }
    act.values = values_;
    return act;
  }

 private:
  const EvalOptions& options_;
  const env::Space& space_;
  const int num_actions_;
  const bool use_model_;
  std::vector<float> values_;    // a continuous action
  std::vector<double> weights_;  // softmax sampling
};

// The video of the first episodes, opened before the first is played (a bad path costs
// nothing): the env is reset to episode 0's seed for the frame size.
std::unique_ptr<io::VideoFile> OpenVideo(const EvalOptions& options, const io::Config& config, env::Env& env,
                                         std::span<float> obs, cv::Mat& frame) {
  if (options.video_path.empty()) return nullptr;
  env.Reset(EvalEpisodeSeed(options.seed, 0), obs);
  env.RenderInto(frame);
  io::VideoOptions vo;
  vo.fps = options.fps > 0.0 ? options.fps : DefaultFps(config);
  if (!options.codec.empty()) {
    vo.codecs = {options.codec};
    vo.fallback_to_mjpg_avi = false;
  }
  return std::make_unique<io::VideoFile>(options.video_path, frame.size(), vo);
}

void AddVideo(io::VideoFile& video, EvalResult& result) {
  video.Finish();
  result.video_path = video.path();
  result.video_codec = io::CodecName(video.fourcc());
  result.video_frames = video.frames();
  result.video_width = video.size().width;
  result.video_height = video.size().height;
  result.video_fps = video.fps();
}

}  // namespace

EvalResult Evaluator::Run(std::span<const float> params, const EvalOptions& options,
                          const std::function<void(int, const EpisodeOutcome&)>& on_episode) {
  ValidateEvalOptions(options);
  const auto t0 = std::chrono::steady_clock::now();
  const nn::HeadKind head = model_->spec().head;
  const bool use_model = options.mode != EvalMode::kRandom;
  if (options.mode == EvalMode::kSample && IsQHead(head)) {
    throw InputError(std::string("--sample: this model has a ") + nn::HeadName(head) +
                     " head, no policy to sample from (use --greedy, with --epsilon for the DQN convention)");
  }
  if (use_model) {
    ASYNCRL_CHECK_EQ(params.size(), model_->num_params());
    std::copy(params.begin(), params.end(), model_->params());
  }

  // the env, with the no-op starts asked for
  io::Config c = config_;
  if (options.noop_max >= 0 && c.env.pixels) c.env.noop_max = options.noop_max;
  std::unique_ptr<env::Env> env = MakeEnv(c);
  const std::optional<env::Action> noop = env::NoopActionOf(c.env.id);
  int noop_max = c.env.pixels ? (noop ? c.env.noop_max : 0) : 0;
  if (!c.env.pixels && options.noop_max > 0 && noop) {
    env = std::make_unique<env::NoopReset>(std::move(env), options.noop_max, *noop);
    noop_max = options.noop_max;
  }

  EvalResult result;
  result.policy = DescribePolicy(options, head, noop_max, noop.has_value(), c.env.id);
  const int obs_size = env->observation_space().Size();
  nn::Matrix obs(obs_size, 1);
  const std::span<float> obs_span(obs.data(), static_cast<size_t>(obs_size));
  ActionChooser chooser(options, action_space_, model_->num_actions(), use_model);
  nn::RecurrentState state;
  cv::Mat frame;
  const std::unique_ptr<io::VideoFile> video = OpenVideo(options, c, *env, obs_span, frame);
  const int video_episodes = std::min(options.episodes, options.video_episodes);

  for (int i = 0; i < options.episodes; ++i) {
    EpisodeOutcome ep;
    ep.seed = EvalEpisodeSeed(options.seed, i);
    Rng rng(DeriveSeed(ep.seed, kStreamEvalPolicy));
    env->Reset(ep.seed, obs_span);
    if (model_->recurrent()) state.Reset(model_->spec().lstm);
    const bool recording = video != nullptr && i < video_episodes;
    const auto record = [&] {
      env->RenderInto(frame);
      DrawCaption(frame, Format(c.env.id, "  episode ", i + 1, "/", options.episodes),
                  Format("step ", ep.length, "  return ", FormatReturn(ep.ret)));
      video->Write(frame);
    };
    if (recording) record();
    while (true) {
      const nn::MatrixMap* out = use_model ? &model_->Forward(obs, model_->recurrent() ? &state : nullptr) : nullptr;
      const env::StepResult res = env->Step(chooser.Choose(out, rng), obs_span);
      ep.ret += env::RawReward(*env, res);
      ++ep.length;
      if (recording) record();
      if (res.done()) {
        ep.truncated = res.truncated && !res.terminated;
        break;
      }
    }
    // hold the final frame for half a second
    for (int k = 1; recording && k < static_cast<int>(video->fps() / 2); ++k) video->Write(frame);
    result.episodes.push_back(ep);
    if (on_episode) on_episode(i, ep);
  }
  if (video != nullptr) AddVideo(*video, result);
  result.stats = Summarise(result.episodes);
  result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return result;
}

EvalResult Evaluate(const Policy& policy, const EvalOptions& options,
                    const std::function<void(int, const EpisodeOutcome&)>& on_episode) {
  ValidateEvalOptions(options);
  const std::string what = "checkpoint " + policy.checkpoint_path;
  Evaluator evaluator(policy.config);
  const std::string signature = evaluator.model().Signature();
  if (signature != policy.header.model_signature) {
    throw InputError(what + ": its model (" + policy.header.model_signature + ") is not the one its config builds (" +
                     signature + ")");
  }
  if (policy.params.size() != evaluator.model().num_params()) {
    throw InputError(
        Format(what, ": ", policy.params.size(), " parameters, the model has ", evaluator.model().num_params()));
  }
  return evaluator.Run(policy.params, options, on_episode);
}

std::string EvalJson(const Policy& policy, const EvalOptions& options, const EvalResult& result) {
  std::vector<double> returns, lengths;
  int64_t truncated = 0;
  for (const auto& e : result.episodes) {
    returns.push_back(e.ret);
    lengths.push_back(static_cast<double>(e.length));
    truncated += e.truncated ? 1 : 0;
  }
  io::JsonObject j;
  j.Add("checkpoint", policy.checkpoint_path)
      .Add("global_steps", policy.header.global_steps)
      .Add("train_wall_s", policy.header.wall_s)
      .Add("algo", policy.header.algo)
      .Add("env_id", policy.config.env.id)
      .Add("mode", EvalModeName(options.mode))
      .Add("epsilon", options.epsilon)
      .Add("policy", result.policy)
      .Add("seed", options.seed)
      .Add("episodes", static_cast<int64_t>(result.episodes.size()))
      .Add("mean_return", result.stats.mean)
      .Add("std_return", result.stats.std)
      .Add("min_return", result.stats.min)
      .Add("max_return", result.stats.max)
      .Add("mean_length", result.stats.mean_length)
      .Add("truncated_episodes", truncated)
      .Add("wall_s", result.wall_s)
      .Add("video", result.video_path)
      .Add("video_codec", result.video_codec)
      .Add("returns", returns)
      .Add("lengths", lengths);
  return j.ToString();
}

}  // namespace asyncrl::runtime
