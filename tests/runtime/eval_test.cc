#include "asyncrl/runtime/eval.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/videoio.hpp>
#include <sstream>
#include <string>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/config.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

fs::path Scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("asyncrl-eval-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

// configs/cartpole_a3c.yaml on one thread, seed 5: bit-for-bit reproducible, solved
// (mean100 >= 475) after 557,855 env steps (about 0.5 s of training on an idle core).
// Limited by steps, not seconds, so that a loaded machine changes nothing but the time.
const std::string& SolvedCartPoleRun() {
  static const std::string dir = [] {
    const std::string d = (Scratch() / "solved").string();
    const io::Config c = io::LoadConfigFile(
        std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml",
        {"runtime.threads=1", "runtime.seed=5", "runtime.max_seconds=0", "runtime.max_steps=3000000"});
    TrainOptions o;
    o.run_dir = d;
    o.console = TrainOptions::Console::kQuiet;
    o.handle_signals = false;
    const TrainResult r = Train(c, o);
    EXPECT_TRUE(r.solved) << "seed 5 should solve CartPole; stop reason " << r.stop_reason;
    return d;
  }();
  return dir;
}

// A checkpoint of the model as initialised, before any update: what the trainer starts from.
std::string UntrainedCheckpoint() {
  static const std::string path = [] {
    io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml");
    c = Resolve(c);
    Evaluator e(c);
    e.model().Init(DeriveSeed(c.runtime.seed, 1));
    io::Checkpoint ck;
    ck.header.config_yaml = io::ToYaml(c);
    ck.header.algo = c.algo;
    ck.header.env_id = c.env.id;
    ck.header.model_signature = e.model().Signature();
    ck.header.num_params = e.model().num_params();
    ck.header.threads = 1;
    const auto* bytes = reinterpret_cast<const uint8_t*>(e.model().params());
    ck.sections.emplace_back("params", std::vector<uint8_t>(bytes, bytes + e.model().num_params() * sizeof(float)));
    return io::WriteCheckpointFile((Scratch() / "untrained").string(), ck, 1);
  }();
  return path;
}

TEST(Eval, SolvedCartPoleScoresAtLeast475Over30Episodes) {
  const Policy p = LoadPolicy(SolvedCartPoleRun());
  EXPECT_EQ(p.run_dir, SolvedCartPoleRun());
  EXPECT_EQ(p.config.env.id, "CartPole-v1");
  EvalOptions o;  // 30 episodes, greedy, seed 0
  const EvalResult r = Evaluate(p, o);
  ASSERT_EQ(r.episodes.size(), 30u);
  EXPECT_GE(r.stats.mean, 475.0) << "std " << r.stats.std << " min " << r.stats.min;
  EXPECT_LE(r.stats.max, 500.0);
  EXPECT_NE(r.policy.find("greedy"), std::string::npos) << r.policy;
  const std::string json = EvalJson(p, o, r);
  EXPECT_NE(json.find("\"mean_return\": "), std::string::npos) << json;
  EXPECT_NE(json.find("\"returns\": ["), std::string::npos) << json;
}

// An untrained policy (near-uniform: policy_gain 0.01) sampled from plays like uniformly
// random actions on the same seeds: the two means differ by less than 4 standard errors.
// (Greedy would not: the argmax of an untrained net is a fixed, arbitrary policy.)
TEST(Eval, UntrainedCheckpointPlaysLikeARandomPolicy) {
  const Policy p = LoadPolicy(UntrainedCheckpoint());
  EXPECT_TRUE(p.run_dir.empty());
  EvalOptions o;
  o.episodes = 100;
  o.mode = EvalMode::kSample;
  const EvalResult sampled = Evaluate(p, o);
  o.mode = EvalMode::kRandom;
  const EvalResult random = Evaluate(p, o);
  const double se = std::sqrt((sampled.stats.std * sampled.stats.std + random.stats.std * random.stats.std) / 100.0);
  EXPECT_LT(std::abs(sampled.stats.mean - random.stats.mean), 4.0 * se)
      << "untrained " << sampled.stats.mean << " +- " << sampled.stats.std << ", random " << random.stats.mean << " +- "
      << random.stats.std;
  // and far below a solved one
  EXPECT_LT(sampled.stats.mean, 100.0);
  for (size_t i = 0; i < random.episodes.size(); ++i) EXPECT_EQ(random.episodes[i].seed, sampled.episodes[i].seed);
}

TEST(Eval, EpisodesAreReproducibleAndSeededApartFromTraining) {
  const Policy p = LoadPolicy(UntrainedCheckpoint());
  EvalOptions o;
  o.episodes = 10;
  o.mode = EvalMode::kSample;
  const EvalResult a = Evaluate(p, o);
  const EvalResult b = Evaluate(p, o);
  o.seed = 1;
  const EvalResult c = Evaluate(p, o);
  o.seed = 0;
  o.episodes = 3;
  const EvalResult prefix = Evaluate(p, o);
  bool differs = false;
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].ret, b.episodes[i].ret);
    differs = differs || a.episodes[i].ret != c.episodes[i].ret;
  }
  EXPECT_TRUE(differs) << "another eval seed should give other episodes";
  for (size_t i = 0; i < prefix.episodes.size(); ++i) EXPECT_EQ(prefix.episodes[i].ret, a.episodes[i].ret);
  // the trainer seeds worker i's env with DeriveSeed(seed, 1000 + i)
  for (uint64_t seed : {0u, 1u, 7u}) {
    for (int i = 0; i < 100; ++i) {
      for (int w = 0; w < 64; ++w) ASSERT_NE(EvalEpisodeSeed(seed, i), DeriveSeed(seed, 1000 + w));
    }
  }
}

TEST(Eval, StatisticsArePopulationMeanStdMinMax) {
  const EvalStats s = Summarise({{.ret = 1.0, .length = 2}, {.ret = 3.0, .length = 4}});
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_DOUBLE_EQ(s.std, 1.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  EXPECT_DOUBLE_EQ(s.mean_length, 3.0);
}

TEST(Eval, RecordsTheFirstEpisodeToAVideo) {
  const Policy p = LoadPolicy(UntrainedCheckpoint());
  EvalOptions o;
  o.episodes = 3;
  o.video_path = (Scratch() / "untrained.avi").string();
  const EvalResult r = Evaluate(p, o);
  ASSERT_EQ(r.video_path, o.video_path);
  EXPECT_EQ(r.video_codec, "Motion JPEG (MJPG)");
  EXPECT_EQ(r.video_width, 600);
  EXPECT_EQ(r.video_height, 400);
  EXPECT_EQ(r.video_fps, 50.0);
  // the reset frame, one per step, the last held for half a second
  EXPECT_EQ(r.video_frames, r.episodes[0].length + 1 + 24);
  cv::VideoCapture cap(o.video_path);
  int frames = 0;
  cv::Mat m;
  while (cap.read(m)) ++frames;
  EXPECT_EQ(frames, r.video_frames);
}

TEST(Eval, ContinuousPixelAndRecurrentPoliciesPlay) {
  for (const std::string& overrides :
       {std::string("env.id=LunarLanderContinuous-v3"), std::string("env.pixels=true"), std::string("model.lstm=8")}) {
    io::Config c = io::ParseConfig("model:\n  hidden: [16]\n", "test", {overrides});
    if (c.env.pixels) c.model.torso = "nature_cnn";
    Evaluator e(c);
    e.model().Init(3);
    std::vector<float> params(e.model().params(), e.model().params() + e.model().num_params());
    EvalOptions o;
    o.episodes = 2;
    for (EvalMode mode : {EvalMode::kGreedy, EvalMode::kSample, EvalMode::kRandom}) {
      o.mode = mode;
      const EvalResult r = e.Run(params, o);
      EXPECT_EQ(r.episodes.size(), 2u) << overrides;
      EXPECT_GT(r.episodes[0].length, 0) << overrides;
      EXPECT_TRUE(std::isfinite(r.stats.mean)) << overrides;
    }
  }
}

TEST(Eval, NoopStartsAreAppliedWhereTheEnvHasANoop) {
  io::Config c = io::ParseConfig("env:\n  id: Acrobot-v1\nmodel:\n  hidden: [16]\n", "test");
  Evaluator e(c);
  e.model().Init(3);
  std::vector<float> params(e.model().params(), e.model().params() + e.model().num_params());
  EvalOptions o;
  o.episodes = 1;
  o.noop_max = 30;
  o.epsilon = 0.05;
  EXPECT_NE(e.Run(params, o).policy.find("up to 30 no-op starts"), std::string::npos);
  o.noop_max = -1;
  EXPECT_NE(e.Run(params, o).policy.find("no no-op starts"), std::string::npos);
}

TEST(Eval, BadInputIsAnInputErrorNamingTheProblem) {
  const auto expect_error = [](const std::function<void()>& f, const std::string& expected) {
    try {
      f();
      ADD_FAILURE() << "no error, expected one mentioning: " << expected;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  expect_error([] { LoadPolicy((Scratch() / "no-such-run").string()); }, "does not exist");
  const fs::path empty_run = Scratch() / "never-checkpointed";
  fs::create_directories(empty_run);
  std::ofstream(empty_run / "config.yaml") << "algo: a3c\n";
  expect_error([&] { LoadPolicy(empty_run.string()); }, "has no checkpoints/");
  fs::create_directories(empty_run / "checkpoints");
  expect_error([&] { LoadPolicy(empty_run.string()); }, "no checkpoint in");
  // a flipped byte
  const fs::path bad = Scratch() / "flipped.bin";
  fs::copy_file(UntrainedCheckpoint(), bad, fs::copy_options::overwrite_existing);
  {
    std::fstream f(bad, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(fs::file_size(bad) / 2));
    f.put('\x5a');
  }
  expect_error([&] { LoadPolicy(bad.string()); }, "CRC-32");

  const Policy p = LoadPolicy(UntrainedCheckpoint());
  EvalOptions o;
  o.episodes = 0;
  expect_error([&] { Evaluate(p, o); }, "--episodes");
  o = {};
  o.epsilon = 1.5;
  expect_error([&] { Evaluate(p, o); }, "--epsilon");
  o = {};
  o.video_path = "/proc/asyncrl-cannot-write.mp4";
  expect_error([&] { Evaluate(p, o); }, "/proc/asyncrl-cannot-write.mp4");
  o.video_path = (Scratch() / "v.mp4").string();
  o.codec = "ZZZZ";
  expect_error([&] { Evaluate(p, o); }, "ZZZZ");
  EXPECT_FALSE(fs::exists(o.video_path));
  o.codec = "toolong";
  expect_error([&] { Evaluate(p, o); }, "FOURCC");
  o = {};
  o.video_path = (Scratch() / "v.gif").string();
  expect_error([&] { Evaluate(p, o); }, "unknown extension");
  // the params of another model
  Policy other = p;
  other.params.pop_back();
  expect_error([&] { Evaluate(other, {}); }, "parameters");
  other = p;
  other.header.model_signature = "mlp[something else]";
  expect_error([&] { Evaluate(other, {}); }, "is not the one its config builds");
}

}  // namespace
}  // namespace asyncrl::runtime
