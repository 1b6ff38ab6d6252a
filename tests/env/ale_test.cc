// The ALE adapter (include/asyncrl/env/ale.h) on the one ROM the ALE ships, Tetris, a free
// homebrew game: built only when CMake finds the ALE, skipped when the ROM is not there.
#include "asyncrl/env/ale.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <set>
#include <thread>

#include "ale/ale_interface.hpp"  // the screen the pixel test recomputes independently
#include "asyncrl/env/cartpole.h"
#include "asyncrl/env/check.h"
#include "asyncrl/env/pixels.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/util/error.h"
#include "env/env_test_util.h"

namespace asyncrl::env {
namespace {

namespace fs = std::filesystem;

constexpr char kTetris[] = "ALE/Tetris-v5";

std::string TetrisRom() { return std::string(ASYNCRL_ALE_TEST_ROMS) + "/tetris.bin"; }

fs::path Scratch() {
  static const fs::path d = [] {
    const fs::path p = fs::temp_directory_path() / ("asyncrl-ale-test-" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

class Ale : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(TetrisRom())) GTEST_SKIP() << "no " << TetrisRom() << " (scripts/build_ale.sh copies it there)";
    ConfigureAle({.rom_path = TetrisRom()}, kTetris);
  }
};

std::vector<float> Obs(const Env& env) { return testing::ObsBuffer(env); }

// A random-play trajectory, each observation kept as a hash (a 210x160 screen per frame
// would not fit thousands of steps): FNV-1a of the floats' bytes, reward and flags.
struct Trace {
  std::vector<uint64_t> obs;
  std::vector<double> rewards;
  std::vector<int> ends;  // 0 running, 1 terminated, 2 truncated
  int resets = 0;
  bool operator==(const Trace&) const = default;
};

uint64_t Hash(std::span<const float> x) {
  uint64_t h = 0xcbf29ce484222325ULL;
  const auto* p = reinterpret_cast<const unsigned char*>(x.data());
  for (std::size_t i = 0; i < x.size_bytes(); ++i) h = (h ^ p[i]) * 0x100000001b3ULL;
  return h;
}

Trace RunRandom(Env& env, Rng& rng, int steps) {
  Trace t;
  std::vector<float> obs = Obs(env);
  std::vector<float> values;
  for (int i = 0; i < steps; ++i) {
    const StepResult r = env.Step(RandomAction(env.action_space(), rng, values), obs);
    t.obs.push_back(Hash(obs));
    t.rewards.push_back(r.reward);
    t.ends.push_back(r.terminated ? 1 : r.truncated ? 2 : 0);
    if (r.done()) {
      env.Reset(std::nullopt, obs);
      t.obs.push_back(Hash(obs));
      ++t.resets;
    }
  }
  return t;
}

TEST_F(Ale, RegistersTheRomUnderGymnasiumsId) {
  EXPECT_EQ(AleRomGame(TetrisRom()), "tetris");
  EXPECT_EQ(AleGameId("space_invaders"), "ALE/SpaceInvaders-v5");
  EXPECT_EQ(AleGameId("pong"), "ALE/Pong-v5");
  const EnvSpec spec = SpecOf(kTetris);
  EXPECT_EQ(spec.max_episode_steps, 108000);
  EXPECT_TRUE(spec.has_noop);
  EXPECT_EQ(spec.render_height, 210);
  EXPECT_EQ(spec.render_width, 160);
  const std::unique_ptr<Env> env = Make(kTetris);
  EXPECT_EQ(env->observation_space().shape, (std::vector<int>{1, 210, 160}));
  EXPECT_TRUE(env->action_space().discrete());
  const cv::Mat frame = env->Render();
  EXPECT_EQ(frame.rows, 210);
  EXPECT_EQ(frame.cols, 160);
  EXPECT_EQ(frame.type(), CV_8UC3);
}

TEST_F(Ale, PassesTheConformanceChecks) {
  const CheckOptions options{.steps = 1000, .seed = testing::TestSeed(2024)};
  const std::vector<CheckResult> results = CheckEnv(kTetris, options);
  ASSERT_EQ(results.size(), CheckNames().size());
  for (const CheckResult& r : results) EXPECT_TRUE(r.passed) << r.name << ": " << r.detail;
}

TEST_F(Ale, SameSeedSameTrajectoryAcrossEpisodesAndThreads) {
  constexpr int kSteps = 1500;
  auto run = [&](uint64_t seed) {
    const std::unique_ptr<Env> env = Make(kTetris);
    std::vector<float> obs = Obs(*env);
    env->Reset(seed, obs);
    Rng rng(DeriveSeed(seed, 1));
    return RunRandom(*env, rng, kSteps);
  };
  const Trace a = run(7);
  ASSERT_EQ(a.obs.size(), static_cast<std::size_t>(kSteps + a.resets));
  EXPECT_GT(std::set<uint64_t>(a.obs.begin(), a.obs.end()).size(), 10u);  // the screen changes
  // four workers at once, each with its own ALEInterface: the same as one alone
  std::vector<Trace> parallel(4);
  std::vector<std::thread> threads;
  for (int i = 0; i < 4; ++i) threads.emplace_back([&, i] { parallel[static_cast<std::size_t>(i)] = run(7); });
  for (std::thread& t : threads) t.join();
  for (const Trace& r : parallel) EXPECT_TRUE(r == a);
  // the action stream differs with the seed, so the trajectories do
  EXPECT_FALSE(run(8) == a);
}

TEST_F(Ale, SeededResetReproducesTheEpisodeOnTheSameEnv) {
  const std::unique_ptr<Env> env = Make(kTetris);
  std::vector<float> obs = Obs(*env);
  auto episode = [&] {
    env->Reset(11, obs);
    Rng rng(DeriveSeed(11, 1));
    return RunRandom(*env, rng, 1500);
  };
  const Trace first = episode();
  EXPECT_TRUE(episode() == first);
}

TEST_F(Ale, RestoreMidEpisodeContinuesIdentically) {
  const std::unique_ptr<Env> env = Make(kTetris);
  std::vector<float> obs = Obs(*env);
  env->Reset(5, obs);
  Rng rng(DeriveSeed(5, 1));
  RunRandom(*env, rng, 700);
  const std::vector<uint8_t> state = env->SaveState();
  const cv::Mat frame_at_save = env->Render();
  const Rng::State rng_at_save = rng.state();
  const Trace after = RunRandom(*env, rng, 1500);

  // a fresh env, another episode under way, then the state: the same frame and future
  const std::unique_ptr<Env> other = Make(kTetris);
  other->Reset(99, obs);
  Rng noise(3);
  RunRandom(*other, noise, 300);
  other->RestoreState(state);
  EXPECT_EQ(cv::norm(other->Render(), frame_at_save, cv::NORM_INF), 0.0);
  Rng replay;
  replay.set_state(rng_at_save);
  EXPECT_TRUE(RunRandom(*other, replay, 1500) == after);

  // another env's bytes are refused with a message
  const std::unique_ptr<Env> cartpole = Make("CartPole-v1");
  EXPECT_THROW(other->RestoreState(cartpole->SaveState()), InputError);
}

// The pixel pipeline on the frame after a seeded reset and after some steps: its 84x84
// observation is cv::resize(INTER_AREA) of the ALE's own getScreenGrayscale (/255), to the
// +-1 the pipeline's resizer documents.
TEST_F(Ale, PixelPipelineFrameIsTheResizedAleGrayscale) {
  PixelOptions o;
  o.action_repeat = 1;
  o.frame_stack = 1;
  o.noop_max = 0;
  o.clip_reward = false;
  const std::unique_ptr<Env> env = MakePixelEnv(kTetris, o);
  ASSERT_EQ(env->observation_space().shape, (std::vector<int>{1, 84, 84}));
  std::vector<float> obs = Obs(*env);
  const AleEnv* ale_env = FindAleEnv(*env);
  ASSERT_NE(ale_env, nullptr);
  auto expect_resized_gray = [&](const char* when) {
    std::vector<unsigned char> gray;
    ale_env->ale().getScreenGrayscale(gray);
    ASSERT_EQ(gray.size(), 210u * 160u);
    const cv::Mat screen(210, 160, CV_8UC1, gray.data());
    cv::Mat expected;
    cv::resize(screen, expected, cv::Size(84, 84), 0, 0, cv::INTER_AREA);
    int off = 0;
    double nonblack = 0;
    for (int i = 0; i < 84 * 84; ++i) {
      const int got = static_cast<int>(std::lround(obs[static_cast<std::size_t>(i)] * 255.0f));
      const int want = expected.data[i];
      EXPECT_LE(std::abs(got - want), 1) << when << " pixel " << i;
      off += got != want;
      nonblack += want > 0;
    }
    EXPECT_LE(off, 84 * 84 / 100) << when;  // +-1 only at the rare half-way pixels
    EXPECT_GT(nonblack, 100) << when;       // a frame with something on it
  };
  env->Reset(3, obs);
  expect_resized_gray("after reset");
  for (int t = 0; t < 200; ++t) env->Step(testing::Act(t % env->action_space().n), obs);
  expect_resized_gray("after 200 steps");
}

TEST_F(Ale, RgbObservationIsTheScreenChannelsFirst) {
  ConfigureAle({.rom_path = TetrisRom(), .obs_type = "rgb"}, kTetris);
  const std::unique_ptr<Env> env = Make(kTetris);
  ConfigureAle({.rom_path = TetrisRom()}, kTetris);
  ASSERT_EQ(env->observation_space().shape, (std::vector<int>{3, 210, 160}));
  std::vector<float> obs = Obs(*env);
  env->Reset(1, obs);
  const cv::Mat rgb = env->Render();
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 210 * 160; i += 97) {
      EXPECT_EQ(std::lround(obs[static_cast<std::size_t>(c * 210 * 160 + i)] * 255.0f), rgb.data[3 * i + c]);
    }
  }
}

TEST_F(Ale, FullActionSpaceHasAllEighteen) {
  const std::unique_ptr<Env> minimal = Make(kTetris);
  ConfigureAle({.rom_path = TetrisRom(), .full_action_space = true}, kTetris);
  const std::unique_ptr<Env> full = Make(kTetris);
  ConfigureAle({.rom_path = TetrisRom()}, kTetris);
  EXPECT_EQ(full->action_space().n, 18);
  EXPECT_LT(minimal->action_space().n, 18);
  EXPECT_GE(minimal->action_space().n, 2);
}

TEST_F(Ale, LivesAreReadThroughTheWrappers) {
  const std::unique_ptr<Env> env = MakePixelEnv(kTetris);
  std::vector<float> obs = Obs(*env);
  env->Reset(1, obs);
  const std::optional<int> lives = AleLivesOf(*env);
  ASSERT_TRUE(lives.has_value());
  EXPECT_EQ(*lives, FindAleEnv(*env)->ale().lives());
  EXPECT_FALSE(AleLivesOf(*Make("CartPole-v1")).has_value());
}

void WriteBytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

TEST_F(Ale, BadRomsAreRefusedWithTheReason) {
  auto message = [](const std::string& path) {
    try {
      AleRomGame(path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(message((Scratch() / "missing.bin").string()).find("no such file"), std::string::npos);
  WriteBytes(Scratch() / "notes.bin", "this is a text file, not a cartridge\n");
  EXPECT_NE(message((Scratch() / "notes.bin").string()).find("not an Atari 2600 ROM image"), std::string::npos);
  // the right size and the name of a supported game, but not its bytes: loadROM would have
  // taken it by its name (and exited on it); the MD5 check refuses it
  WriteBytes(Scratch() / "tetris.bin", std::string(4096, 'x'));
  EXPECT_NE(message((Scratch() / "tetris.bin").string()).find("not an Atari 2600 ROM the ALE supports"),
            std::string::npos);
  // the real ROM cut short
  std::ifstream in(TetrisRom(), std::ios::binary);
  std::string rom((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  WriteBytes(Scratch() / "cut.bin", rom.substr(0, rom.size() / 2));
  EXPECT_NE(message((Scratch() / "cut.bin").string()).find("not an Atari 2600 ROM"), std::string::npos);
  EXPECT_NE(message(Scratch().string()).find("not a regular file"), std::string::npos);
}

TEST_F(Ale, AnAleIdWithoutRomSaysWhereToPutIt) {
  try {
    ConfigureAle({}, "ALE/SpaceInvaders-v5");
    FAIL() << "accepted an id without a ROM";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("space_invaders.bin"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ConfigureAle({.rom_path = TetrisRom()}, "ALE/Pong-v5"), InputError);  // another game's ROM
  EXPECT_THROW(ConfigureAle({.rom_path = "", .obs_type = "hsv"}, kTetris), InputError);
}

}  // namespace
}  // namespace asyncrl::env
