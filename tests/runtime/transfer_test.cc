#include "asyncrl/runtime/transfer.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/error.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;

fs::path Scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("asyncrl-transfer-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

TrainOptions Quiet(const std::string& dir) {
  TrainOptions o;
  o.run_dir = dir;
  o.console = TrainOptions::Console::kQuiet;
  o.handle_signals = false;
  return o;
}

io::Config CartPole(std::vector<std::string> overrides = {}) {
  overrides.insert(overrides.begin(), {"runtime.threads=1", "runtime.max_seconds=0"});
  return io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml", overrides);
}

// configs/cartpole_a3c.yaml on one thread, seed 5: bit-for-bit reproducible, solved
// (mean100 >= 475) after about 0.56M env steps, ~1 s; limited by steps, not seconds.
const std::string& SolvedCartPoleRun() {
  static const std::string dir = [] {
    const std::string d = (Scratch() / "solved").string();
    const TrainResult r = Train(CartPole({"runtime.seed=5", "runtime.max_steps=3000000"}), Quiet(d));
    EXPECT_TRUE(r.solved) << "seed 5 should solve CartPole; stop reason " << r.stop_reason;
    return d;
  }();
  return dir;
}

std::vector<NamedLayer> Layers(std::initializer_list<std::pair<const char*, const char*>> named) {
  std::vector<NamedLayer> out;
  size_t offset = 0;
  for (const auto& [name, shape] : named) {
    out.push_back({name, shape, offset, 10});
    offset += 10;
  }
  return out;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no InputError)";
}

TEST(Transfer, LayersAreNamedInModelOrderWithTheirShapesAndOffsets) {
  nn::ModelSpec spec;
  spec.hidden = {16, 8};
  spec.lstm = 4;
  const nn::Model model(spec, nn::Shape{{6}}, 3);
  const std::vector<NamedLayer> layers = NamedLayers(model);
  ASSERT_EQ(layers.size(), 4u);
  EXPECT_EQ(layers[0].name, "torso.0");
  EXPECT_EQ(layers[0].shape, "linear 6->16");
  EXPECT_EQ(layers[0].offset, 0u);
  EXPECT_EQ(layers[0].count, 16u * 6 + 16);
  EXPECT_EQ(layers[1].name, "torso.1");
  EXPECT_EQ(layers[1].offset, layers[0].count);
  EXPECT_EQ(layers[2].name, "lstm");
  EXPECT_EQ(layers[3].name, "head");
  EXPECT_EQ(layers[3].shape, "policy_value(3) 4->4");
  EXPECT_EQ(layers[3].offset + layers[3].count, model.num_params());
}

TEST(Transfer, AllLoadsTheLayersOfSameNameAndShapeAndReportsTheRest) {
  const auto target = Layers({{"torso.0", "linear 8->64"}, {"torso.1", "linear 64->64"}, {"head", "q(4) 64->4"}});
  const auto source = Layers({{"torso.0", "linear 8->64"}, {"head", "policy_value(4) 64->5"}});
  const std::vector<LayerMatch> m = MatchLayers(target, source, {"all"});
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0].fate, LayerFate::kLoaded);
  EXPECT_EQ(m[0].Line(), "torso.0  linear 8->64 (10 params): loaded");
  EXPECT_EQ(m[1].fate, LayerFate::kFresh);
  EXPECT_EQ(m[1].Line(), "torso.1  linear 64->64 (10 params): kept fresh (the source has no torso.1)");
  EXPECT_EQ(m[2].fate, LayerFate::kMismatch);
  EXPECT_NE(m[2].Line().find("shape mismatch"), std::string::npos) << m[2].Line();
  EXPECT_NE(m[2].Line().find("policy_value(4) 64->5"), std::string::npos) << m[2].Line();
}

TEST(Transfer, TorsoSelectsTheTorsoAndAnExplicitNameMustMatch) {
  const auto target = Layers({{"torso.0", "linear 8->64"}, {"head", "gaussian_value(2) 64->5"}});
  const auto source = Layers({{"torso.0", "linear 8->64"}, {"head", "policy_value(4) 64->5"}});
  const std::vector<LayerMatch> m = MatchLayers(target, source, {"torso"});
  EXPECT_EQ(m[0].fate, LayerFate::kLoaded);
  EXPECT_EQ(m[1].fate, LayerFate::kFresh);
  EXPECT_EQ(m[1].Line(), "head  gaussian_value(2) 64->5 (10 params): kept fresh (not in model.init_layers)");
  // the same by name; the head asked for by name has another shape
  EXPECT_EQ(MatchLayers(target, source, {"torso.0"})[0].fate, LayerFate::kLoaded);
  EXPECT_EQ(ErrorOf([&] {
              MatchLayers(target, source, {"torso.0", "head"});
            }),
            "model.init_layers: head is gaussian_value(2) 64->5 (10 params) here but policy_value(4) 64->5 (10 "
            "params) in the source");
}

TEST(Transfer, NothingMatchingUnknownNamesAndLayersTheSourceLacksAreErrors) {
  const auto target = Layers({{"torso.0", "linear 4->16"}, {"head", "policy_value(2) 16->3"}});
  const auto other = Layers({{"torso.0", "linear 6->16"}, {"head", "policy_value(3) 16->4"}});
  const std::string nothing = ErrorOf([&] { MatchLayers(target, other, {"all"}); });
  EXPECT_EQ(nothing.rfind("model.init_layers: [all] matches no layer of the source network", 0), 0u) << nothing;
  EXPECT_EQ(ErrorOf([&] { MatchLayers(target, target, {"torso.7"}); }),
            "model.init_layers: 'torso.7' is no layer of this network (its layers: torso.0, head; or all, torso)");
  const auto headless = Layers({{"torso.0", "linear 4->16"}});
  EXPECT_EQ(ErrorOf([&] { MatchLayers(target, headless, {"head"}); }),
            "model.init_layers: the source network has no layer head (its layers: torso.0)");
}

TEST(Transfer, FrozenRangesCoverTheNamedLayers) {
  const auto layers = Layers({{"torso.0", "a"}, {"torso.1", "b"}, {"head", "c"}});
  const std::vector<ParamRange> r = LayerRanges(layers, {"torso"}, "model.freeze");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].begin, 0u);
  EXPECT_EQ(r[1].end, 20u);
  std::vector<float> grad(30, 1.0f);
  ZeroFrozen(grad.data(), LayerRanges(layers, {"torso.1"}, "model.freeze"));
  for (size_t i = 0; i < grad.size(); ++i) EXPECT_EQ(grad[i], i >= 10 && i < 20 ? 0.0f : 1.0f) << i;
  EXPECT_NE(ErrorOf([&] { LayerRanges(layers, {"lstm"}, "model.freeze"); }).find("model.freeze: 'lstm'"),
            std::string::npos);
}

// The acceptance check: a network initialised from a solved CartPole run plays like it
// before any update, greedy >= 475 over 30 episodes, where a fresh network scores far less.
TEST(Transfer, InitFromASolvedCartPoleRunStartsSolved) {
  io::Config c = CartPole({"runtime.seed=11"});
  c.model.init_from = SolvedCartPoleRun();
  Evaluator fresh(c);
  fresh.model().Init(123);
  EvalOptions o;  // 30 episodes, greedy
  const double untrained = fresh.Run({fresh.model().params(), fresh.model().num_params()}, o).stats.mean;
  std::vector<std::string> notes;
  InitFromSource(c, fresh.model(), &notes);
  ASSERT_EQ(notes.size(), 3u);  // the source, torso.0, head
  EXPECT_NE(notes[1].find("torso.0  linear 4->128 (640 params): loaded"), std::string::npos) << notes[1];
  const Policy source = LoadPolicy(SolvedCartPoleRun());
  ASSERT_EQ(source.params.size(), fresh.model().num_params());
  EXPECT_EQ(std::memcmp(source.params.data(), fresh.model().params(), source.params.size() * sizeof(float)), 0);
  const EvalResult r = fresh.Run({fresh.model().params(), fresh.model().num_params()}, o);
  EXPECT_GE(r.stats.mean, 475.0) << "min " << r.stats.min;
  EXPECT_LT(untrained, 475.0);
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Freezing the torso: after training, its parameters are bit-identical to the source's,
// while the head, trained, has moved; the run records where it came from.
TEST(Transfer, FrozenLayersAreBitIdenticalAfterTraining) {
  const io::Config c = CartPole(
      {"runtime.seed=3", "runtime.max_steps=20000", "model.init_from=" + SolvedCartPoleRun(), "model.freeze=torso"});
  const std::string dir = (Scratch() / "frozen").string();
  const TrainResult r = Train(c, Quiet(dir));
  ASSERT_EQ(r.stop_reason, "max_steps");
  ASSERT_GT(r.updates, 100);
  const Policy source = LoadPolicy(SolvedCartPoleRun());
  const Policy trained = LoadPolicy(dir);
  Evaluator e(trained.config);
  const std::vector<NamedLayer> layers = NamedLayers(e.model());
  ASSERT_EQ(layers.size(), 2u);
  const NamedLayer& torso = layers[0];
  const NamedLayer& head = layers[1];
  EXPECT_EQ(std::memcmp(source.params.data() + torso.offset, trained.params.data() + torso.offset,
                        torso.count * sizeof(float)),
            0)
      << "the frozen torso changed";
  EXPECT_NE(
      std::memcmp(source.params.data() + head.offset, trained.params.data() + head.offset, head.count * sizeof(float)),
      0)
      << "the head did not train";
  // provenance: the checkpoint file read, in config.yaml and summary.json
  const std::string ckpt = fs::absolute(LoadPolicy(SolvedCartPoleRun()).checkpoint_path).lexically_normal().string();
  EXPECT_EQ(trained.config.model.init_from, ckpt);
  const std::string summary = Slurp(fs::path(dir) / "summary.json");
  EXPECT_NE(summary.find("\"init_from\": \"" + ckpt + "\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"init_from_run\": \"solved\""), std::string::npos) << summary;
}

TEST(Transfer, AFrozenLayerThatIsNotLoadedIsAnError) {
  const io::Config c =
      CartPole({"model.init_from=" + SolvedCartPoleRun(), "model.init_layers=torso", "model.freeze=[head]"});
  const std::string e = ErrorOf([&] { CheckTransfer(c); });
  EXPECT_EQ(e.rfind("model.freeze: head is frozen but not loaded from model.init_from", 0), 0u) << e;
}

TEST(Transfer, AMissingSourceIsAnErrorNamingIt) {
  io::Config c = CartPole();
  c.model.init_from = (Scratch() / "no-such-run").string();
  const std::string e = ErrorOf([&] { CheckTransfer(c); });
  EXPECT_NE(e.find("model.init_from: '" + c.model.init_from + "' does not exist"), std::string::npos) << e;
}

}  // namespace
}  // namespace asyncrl::runtime
