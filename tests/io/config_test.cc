#include "asyncrl/io/config.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

// the message of the InputError that fn throws; a test failure if it throws none
std::string InputErrorOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an InputError";
  return "";
}

std::string ParseError(const std::string& yaml, const std::vector<std::string>& overrides = {}) {
  return InputErrorOf([&] { ParseConfig(yaml, "configs/x.yaml", overrides); });
}

#define EXPECT_CONTAINS(text, part) EXPECT_NE(std::string(text).find(part), std::string::npos) << "message: " << (text)

// a config with every key away from its default
Config Modified() {
  Config c;
  c.env.id = "LunarLander-v3";
  c.env.max_episode_steps = 1000;
  c.model.torso = "a3c_cnn";
  c.model.hidden = {256, 64, 7};
  c.model.activation = "tanh";
  c.model.lstm = 256;
  c.model.init = "he";
  c.model.policy_gain = 0.1f + 0.2f;
  c.model.value_gain = std::nextafter(1.0f, 2.0f);
  c.model.init_from = "runs/source/checkpoints/ckpt-100.bin";
  c.model.init_layers = {"torso.0", "head"};
  c.model.freeze = {"torso.0"};
  c.env.gravity = -5.5;
  c.env.enable_wind = true;
  c.env.wind_power = 3.25;
  c.env.turbulence_power = 0.75;
  c.a3c.t_max = 20;
  c.a3c.gamma = 0.1 + 0.2;
  c.a3c.entropy_beta = 1e-300;
  c.a3c.value_coef = 0.25;
  c.acer.t_max = 7;
  c.acer.replay_ratio = 0.1 + 0.2;
  c.acer.replay_capacity = 123457;
  c.acer.trust_region = false;
  c.acer.average_alpha = 0.995;
  c.dqn.target = "sarsa";
  c.dqn.dueling = true;
  c.dqn.n_step = 3;
  c.dqn.gamma = 0.97;
  c.dqn.loss = "mse";
  c.dqn.huber_delta = 2.5;
  c.dqn.target_update = 500;
  c.dqn.tau = 0.005;
  c.dqn.replay_capacity = 50000;
  c.dqn.replay_start = 2000;
  c.dqn.batch_size = 64;
  c.dqn.update_every = 1;
  c.dqn.prioritized = true;
  c.dqn.priority_alpha = 0.7;
  c.dqn.priority_beta = 0.5;
  c.dqn.priority_beta_steps = 77777;
  c.dqn.priority_eps = 1e-3;
  c.dqn.t_max = 20;
  c.dqn.epsilon_start = 0.9;
  c.dqn.epsilon_final = 0.01;
  c.dqn.epsilon_steps = 12345;
  c.dqn.epsilon_draw = true;
  c.dqn.eval_epsilon = 0.001;
  c.optim.lr = 1.0 / 3.0;
  c.optim.lr_schedule = "linear";
  c.optim.lr_anneal_steps = 123456789012;
  c.optim.rms_decay = 0.95;
  c.optim.rms_eps = 1e-5;
  c.optim.clip_norm = 0.0;
  c.runtime.threads = 3;
  c.runtime.seed = std::numeric_limits<uint64_t>::max();
  c.runtime.max_steps = 9000000000;
  c.runtime.max_seconds = 12.5;
  c.runtime.target_return = -123.456;
  c.runtime.stop_on_target = false;
  c.runtime.run_dir = "runs/my run: #2 \"quoted\" \\ \t end";
  c.runtime.log_every_s = 0.25;
  c.runtime.max_nonfinite = 7;
  c.eval.every_steps = 25000;
  c.eval.episodes = 7;
  c.eval.seed = 99;
  return c;
}

// ---- defaults ----

TEST(ConfigDefaults, EmptyTextGivesStructDefaults) {
  const Config c = ParseConfig("", "empty.yaml");
  EXPECT_TRUE(c == Config{});
  EXPECT_EQ(c.algo, "a3c");
  EXPECT_EQ(c.env.id, "CartPole-v1");
  EXPECT_EQ(c.model.hidden, std::vector<int>{128});
  EXPECT_EQ(c.a3c.t_max, 5);
  EXPECT_DOUBLE_EQ(c.a3c.entropy_beta, 0.01);
  EXPECT_DOUBLE_EQ(c.optim.rms_eps, 0.1);
  EXPECT_EQ(c.runtime.threads, 16);
  EXPECT_TRUE(std::isnan(c.runtime.target_return));
  EXPECT_NO_THROW(Validate(c));
}

TEST(ConfigDefaults, EmptySectionsAndCommentsKeepDefaults) {
  const Config c = ParseConfig("# only a comment\na3c:\nmodel: {}\n", "x.yaml");
  EXPECT_TRUE(c == Config{});
}

TEST(ConfigDefaults, KeysListEveryFieldOnceInOrder) {
  const std::vector<std::string> keys = ConfigKeys();
  ASSERT_FALSE(keys.empty());
  EXPECT_EQ(keys.front(), "algo");
  EXPECT_EQ(keys.back(), "mpi.start_timeout_s");  // the mpi section (issue 21) is last
  std::map<std::string, int> count;
  for (const std::string& k : keys) ++count[k];
  for (const auto& [k, n] : count) EXPECT_EQ(n, 1) << k;
}

// The field table must name every member: an aggregate takes at most as many
// initialisers as it has members, so counting them guards against a new field that was
// added to a struct but not to its table (it would be missing from YAML, --set, docs).
struct AnyMember {
  template <typename T>
  operator T&() const;  // never defined: only used in unevaluated checks
};

template <typename T, typename... Args>
consteval std::size_t MemberCount() {
  if constexpr (requires { T{Args{}..., AnyMember{}}; }) {
    return MemberCount<T, Args..., AnyMember>();
  } else {
    return sizeof...(Args);
  }
}

std::size_t KeysIn(const std::string& section) {
  std::size_t n = 0;
  for (const std::string& k : ConfigKeys()) n += k.rfind(section + ".", 0) == 0;
  return n;
}

TEST(ConfigDefaults, TableCoversEveryStructMember) {
  EXPECT_EQ(KeysIn("env"), MemberCount<EnvConfig>());
  EXPECT_EQ(KeysIn("model"), MemberCount<ModelConfig>());
  EXPECT_EQ(KeysIn("a3c"), MemberCount<A3CConfig>());
  EXPECT_EQ(KeysIn("dqn"), MemberCount<DqnConfig>());
  EXPECT_EQ(KeysIn("reinforce"), MemberCount<ReinforceConfig>());
  EXPECT_EQ(KeysIn("optim"), MemberCount<OptimConfig>());
  EXPECT_EQ(KeysIn("runtime"), MemberCount<RuntimeConfig>());
  EXPECT_EQ(KeysIn("checkpoint"), MemberCount<CheckpointConfig>());
  EXPECT_EQ(KeysIn("eval"), MemberCount<EvalConfig>());
  std::map<std::string, int> top_level;  // sections and top-level keys
  for (const std::string& k : ConfigKeys()) top_level[k.substr(0, k.find('.'))] = 1;
  EXPECT_EQ(top_level.size(), MemberCount<Config>());
}

// ---- every type ----

TEST(ConfigParse, ReadsEveryType) {
  const Config c = ParseConfig(R"(
algo: a3c
env:
  id: LunarLander-v3
  max_episode_steps: 1000
model:
  torso: nature_cnn
  hidden: [512]
  activation: tanh
  lstm: 256
  init: xavier
  policy_gain: 0.5
  value_gain: 2
a3c:
  t_max: 20
  gamma: 0.95
  entropy_beta: 0
  value_coef: 1.0
optim:
  lr: 1e-3
  lr_schedule: linear
  lr_anneal_steps: 1e6
  rms_decay: 0
  rms_eps: 1.0e-5
  clip_norm: 0
runtime:
  threads: 4
  seed: 18446744073709551615
  max_steps: +2000000
  max_seconds: 60
  target_return: -120.5
  stop_on_target: false
  run_dir: runs/test
  log_every_s: 0.5
  max_nonfinite: 1
)",
                               "every.yaml");
  EXPECT_EQ(c.env.id, "LunarLander-v3");
  EXPECT_EQ(c.env.max_episode_steps, 1000);
  EXPECT_EQ(c.model.torso, "nature_cnn");
  EXPECT_EQ(c.model.hidden, std::vector<int>{512});
  EXPECT_EQ(c.model.activation, "tanh");
  EXPECT_EQ(c.model.lstm, 256);
  EXPECT_EQ(c.model.init, "xavier");
  EXPECT_EQ(c.model.policy_gain, 0.5f);
  EXPECT_EQ(c.model.value_gain, 2.0f);
  EXPECT_EQ(c.a3c.t_max, 20);
  EXPECT_EQ(c.a3c.gamma, 0.95);
  EXPECT_EQ(c.a3c.entropy_beta, 0.0);
  EXPECT_EQ(c.a3c.value_coef, 1.0);
  EXPECT_EQ(c.optim.lr, 1e-3);
  EXPECT_EQ(c.optim.lr_schedule, "linear");
  EXPECT_EQ(c.optim.lr_anneal_steps, 1000000);
  EXPECT_EQ(c.optim.rms_decay, 0.0);
  EXPECT_EQ(c.optim.rms_eps, 1e-5);
  EXPECT_EQ(c.optim.clip_norm, 0.0);
  EXPECT_EQ(c.runtime.threads, 4);
  EXPECT_EQ(c.runtime.seed, std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(c.runtime.max_steps, 2000000);
  EXPECT_EQ(c.runtime.max_seconds, 60.0);
  EXPECT_EQ(c.runtime.target_return, -120.5);
  EXPECT_FALSE(c.runtime.stop_on_target);
  EXPECT_EQ(c.runtime.run_dir, "runs/test");
  EXPECT_EQ(c.runtime.log_every_s, 0.5);
  EXPECT_EQ(c.runtime.max_nonfinite, 1);
}

TEST(ConfigParse, TargetReturnAutoAndNullMeanNaN) {
  for (const char* text : {"auto", "\"auto\"", "null", "~", ""}) {
    const Config c = ParseConfig(std::string("runtime:\n  target_return: ") + text + "\n", "t");
    EXPECT_TRUE(std::isnan(c.runtime.target_return)) << text;
  }
  EXPECT_EQ(ParseConfig("runtime: {target_return: 475}", "t").runtime.target_return, 475.0);
}

TEST(ConfigParse, BooleansAndFlowMaps) {
  EXPECT_TRUE(ParseConfig("runtime: {stop_on_target: true}", "t").runtime.stop_on_target);
  EXPECT_FALSE(ParseConfig("runtime: {stop_on_target: False}", "t").runtime.stop_on_target);
}

TEST(ConfigParse, EmptyHiddenIsFineForCnnTorso) {
  const Config c = ParseConfig("model: {torso: a3c_cnn, hidden: []}", "t");
  EXPECT_TRUE(c.model.hidden.empty());
}

// ---- round trip ----

TEST(ConfigRoundTrip, Defaults) {
  const Config c;
  const std::string yaml = ToYaml(c);
  EXPECT_TRUE(ParseConfig(yaml, "resolved.yaml") == c) << yaml;
  EXPECT_CONTAINS(yaml, "target_return: auto\n");
  EXPECT_CONTAINS(yaml, "  lr: 0.0007\n");
  EXPECT_CONTAINS(yaml, "  clip_norm: 40.0\n");
  EXPECT_CONTAINS(yaml, "  hidden: [128]\n");
}

TEST(ConfigRoundTrip, EveryKeyPresentInFixedOrder) {
  const std::string yaml = ToYaml(Config{});
  std::size_t last = 0;
  for (const std::string& key : ConfigKeys()) {
    const std::string leaf = key.substr(key.find('.') + 1);
    const std::size_t at = yaml.find(leaf + ": ", last);
    ASSERT_NE(at, std::string::npos) << key << "\n" << yaml;
    last = at;
  }
  EXPECT_EQ(yaml.rfind("algo: a3c\nenv:\n", 0), 0u) << yaml;
}

TEST(ConfigRoundTrip, ModifiedConfigReadsBackExactly) {
  const Config c = Modified();
  ASSERT_FALSE(c == Config{});
  const std::string yaml = ToYaml(c);
  const Config back = ParseConfig(yaml, "resolved.yaml");
  EXPECT_TRUE(back == c) << yaml;
  EXPECT_EQ(back.runtime.run_dir, c.runtime.run_dir);
  EXPECT_EQ(back.a3c.gamma, 0.1 + 0.2);
  EXPECT_EQ(back.model.value_gain, std::nextafter(1.0f, 2.0f));
  EXPECT_EQ(ToYaml(back), yaml);
}

TEST(ConfigRoundTrip, AwkwardStringsAreQuoted) {
  const std::vector<std::string> awkward = {
      "", "true", "null", "auto", "123", "-x", "a: b", "#c", "\xc3\xa9/\xc3\xbc", "line\nbreak", "nul\x01"};
  for (const std::string& s : awkward) {
    Config c;
    c.runtime.run_dir = s;
    const Config back = ParseConfig(ToYaml(c), "r");
    EXPECT_EQ(back.runtime.run_dir, s);
  }
}

TEST(ConfigRoundTrip, EqualityTreatsEveryField) {
  const Config base;
  for (const std::string set : {"algo=a3c", "env.id=X", "model.hidden=[1]", "model.policy_gain=0.02",
                                "runtime.target_return=1", "runtime.seed=1", "runtime.stop_on_target=false"}) {
    Config c;
    ApplyOverride(c, set);
    EXPECT_EQ(c == base, set == "algo=a3c") << set;
  }
}

// ---- the dqn section's cross-field rules ----

TEST(ConfigDqn, RulesThatSpanFieldsNameTheKey) {
  EXPECT_CONTAINS(ParseError("algo: dqn\ndqn: {target: sarsa}\n"), "dqn.target: sarsa bootstraps");
  EXPECT_EQ(ParseConfig("algo: async_q\ndqn: {target: sarsa}\n", "x").dqn.target, "sarsa");
  EXPECT_CONTAINS(ParseError("algo: dqn\ndqn: {prioritized: true}\n"), "dqn.priority_beta_steps");
  EXPECT_EQ(ParseConfig("algo: dqn\ndqn: {prioritized: true}\nruntime: {max_steps: 1000}\n", "x").dqn.prioritized,
            true);
  EXPECT_CONTAINS(ParseError("algo: dqn\ndqn: {replay_capacity: 100, replay_start: 60}\n"),
                  "dqn.replay_start: 60 is more than half");
  EXPECT_CONTAINS(ParseError("algo: dqn\ndqn: {replay_capacity: 4, n_step: 3, replay_start: 0}\n"),
                  "dqn.replay_capacity: 4 must exceed");
  EXPECT_CONTAINS(ParseError("dqn: {target: triple}\n"), "dqn.target: 'triple' is not one of max, double, sarsa");
  EXPECT_CONTAINS(ParseError("algo: dqm\n"), "did you mean dqn?");
}

// ---- overrides ----

TEST(ConfigOverride, AppliedInOrderAfterTheFile) {
  const Config c = ParseConfig("a3c: {t_max: 5}\noptim: {lr: 0.01}\n", "x.yaml",
                               {"a3c.t_max=20", "optim.lr=1e-4", "a3c.t_max = 30"});
  EXPECT_EQ(c.a3c.t_max, 30);
  EXPECT_EQ(c.optim.lr, 1e-4);
}

TEST(ConfigOverride, ListsAutoBoolsAndStrings) {
  const Config c = ParseConfig("runtime: {target_return: 200}", "x.yaml",
                               {"model.hidden=[64, 64]", "runtime.target_return=auto", "runtime.stop_on_target=false",
                                "runtime.run_dir=runs/a #1: b", "env.id='CartPole-v1'", "algo=a3c"});
  EXPECT_EQ(c.model.hidden, (std::vector<int>{64, 64}));
  EXPECT_TRUE(std::isnan(c.runtime.target_return));
  EXPECT_FALSE(c.runtime.stop_on_target);
  EXPECT_EQ(c.runtime.run_dir, "runs/a #1: b");
  EXPECT_EQ(c.env.id, "CartPole-v1");
}

TEST(ConfigOverride, OverrideCanFixAFileValueBeforeValidation) {
  // the file alone is invalid; the override makes it valid before checks run
  const Config c = ParseConfig("a3c: {gamma: 1.5}", "x.yaml", {"a3c.gamma=0.9"});
  EXPECT_EQ(c.a3c.gamma, 0.9);
}

TEST(ConfigOverride, ApplyOverrideThenValidate) {
  Config c;
  ApplyOverride(c, "runtime.threads=2");
  EXPECT_EQ(c.runtime.threads, 2);
  ApplyOverride(c, "runtime.threads=0");  // ranges are Validate's job
  EXPECT_EQ(InputErrorOf([&] { Validate(c); }), "runtime.threads: 0 is out of range [1, 1024]");
}

// ---- bad configs: each message exactly ----

TEST(ConfigErrors, UnknownKeySuggestsNearest) {
  EXPECT_EQ(ParseError("a3c:\n  tmax: 5\n"), "configs/x.yaml: a3c.tmax: unknown key (did you mean a3c.t_max?)");
}

TEST(ConfigErrors, KeyInWrongSectionSuggestsItsSection) {
  EXPECT_EQ(ParseError("a3c: {lr: 0.001}"), "configs/x.yaml: a3c.lr: unknown key (did you mean optim.lr?)");
}

TEST(ConfigErrors, UnknownKeyWithoutNearKeyHasNoSuggestion) {
  EXPECT_EQ(ParseError("optim: {momentum_of_the_moon: 1}"), "configs/x.yaml: optim.momentum_of_the_moon: unknown key");
}

TEST(ConfigErrors, UnknownSectionSuggestsNearest) {
  EXPECT_EQ(ParseError("a3cc:\n  t_max: 5\n"), "configs/x.yaml: a3cc: unknown section (did you mean a3c?)");
}

TEST(ConfigErrors, TopLevelLeafSuggestsItsSection) {
  EXPECT_EQ(ParseError("gamma: 0.9"), "configs/x.yaml: gamma: unknown key (did you mean a3c.gamma?)");
}

TEST(ConfigErrors, WrongTypeNumber) {
  EXPECT_EQ(ParseError("optim:\n  lr: fast\n"), "configs/x.yaml: optim.lr: expected a number, got 'fast'");
  EXPECT_EQ(ParseError("optim: {lr: }"), "configs/x.yaml: optim.lr: expected a number, got nothing");
  EXPECT_EQ(ParseError("optim: {lr: .nan}"), "configs/x.yaml: optim.lr: expected a number, got '.nan'");
}

TEST(ConfigErrors, WrongTypeList) {
  EXPECT_EQ(ParseError("model: {hidden: 64}"), "configs/x.yaml: model.hidden: expected a list of integers, got '64'");
  EXPECT_EQ(ParseError("model: {hidden: [64, wide]}"),
            "configs/x.yaml: model.hidden: expected a list of integers, got [64, wide]");
  EXPECT_EQ(ParseError("model: {hidden: [64, 1.5]}"),
            "configs/x.yaml: model.hidden: expected a list of integers, got [64, 1.5]");
}

TEST(ConfigErrors, WrongTypeIntegerRejectsFraction) {
  EXPECT_EQ(ParseError("a3c: {t_max: 3.5}"), "configs/x.yaml: a3c.t_max: expected an integer, got '3.5'");
  EXPECT_EQ(ParseError("runtime: {seed: [1]}"), "configs/x.yaml: runtime.seed: expected an integer, got [1]");
}

TEST(ConfigErrors, WrongTypeBool) {
  EXPECT_EQ(ParseError("runtime: {stop_on_target: yes}"),
            "configs/x.yaml: runtime.stop_on_target: expected true or false, got 'yes'");
  EXPECT_EQ(ParseError("runtime: {stop_on_target: 1}"),
            "configs/x.yaml: runtime.stop_on_target: expected true or false, got '1'");
}

TEST(ConfigErrors, WrongTypeStringAndAuto) {
  EXPECT_EQ(ParseError("env: {id: [CartPole-v1]}"), "configs/x.yaml: env.id: expected a string, got [CartPole-v1]");
  EXPECT_EQ(ParseError("runtime: {target_return: solved}"),
            "configs/x.yaml: runtime.target_return: expected a number or auto, got 'solved'");
}

TEST(ConfigErrors, OutOfRangeClosed) {
  EXPECT_EQ(ParseError("a3c:\n  gamma: 1.5\n"), "configs/x.yaml: a3c.gamma: 1.5 is out of range [0, 1]");
}

TEST(ConfigErrors, OutOfRangeInteger) {
  EXPECT_EQ(ParseError("runtime: {threads: 0}"), "configs/x.yaml: runtime.threads: 0 is out of range [1, 1024]");
  EXPECT_EQ(ParseError("runtime: {threads: 99999999999}"),
            "configs/x.yaml: runtime.threads: 99999999999 is out of range [1, 1024]");
  EXPECT_EQ(ParseError("runtime: {max_steps: -1}"), "configs/x.yaml: runtime.max_steps: -1 is out of range [0, inf)");
  EXPECT_EQ(ParseError("runtime: {seed: -1}"),
            "configs/x.yaml: runtime.seed: -1 is out of range [0, 18446744073709551615]");
}

TEST(ConfigErrors, OutOfRangeOpenBounds) {
  EXPECT_EQ(ParseError("optim: {lr: 0}"), "configs/x.yaml: optim.lr: 0 is out of range (0, 1]");
  EXPECT_EQ(ParseError("optim: {rms_decay: 1}"), "configs/x.yaml: optim.rms_decay: 1 is out of range [0, 1)");
  EXPECT_EQ(ParseError("runtime: {log_every_s: 0}"), "configs/x.yaml: runtime.log_every_s: 0 is out of range (0, inf)");
}

TEST(ConfigParse, TransferKeysTakeANameOrAListOfNames) {
  const Config c =
      ParseConfig("model:\n  init_from: runs/a\n  init_layers: torso\n  freeze: [torso.0, torso.1]\n", "x");
  EXPECT_EQ(c.model.init_from, "runs/a");
  EXPECT_EQ(c.model.init_layers, std::vector<std::string>{"torso"});
  EXPECT_EQ(c.model.freeze, (std::vector<std::string>{"torso.0", "torso.1"}));
  EXPECT_EQ(Config{}.model.init_layers, std::vector<std::string>{"all"});
  const Config o = ParseConfig("", "x", {"model.init_from=r", "model.init_layers=[torso.0, head]"});
  EXPECT_EQ(o.model.init_layers, (std::vector<std::string>{"torso.0", "head"}));
  EXPECT_NE(ToYaml(o).find("  init_layers: [torso.0, head]\n"), std::string::npos) << ToYaml(o);
}

TEST(ConfigErrors, TransferKeys) {
  EXPECT_EQ(ParseError("model: {init_layers: {a: 1}}"),
            "configs/x.yaml: model.init_layers: expected a string or a list of strings, got {a: 1}");
  EXPECT_EQ(ParseError("model: {freeze: [torso.0]}"),
            "configs/x.yaml: model.freeze: freezes loaded layers, but model.init_from is empty (nothing is loaded)");
  EXPECT_EQ(ParseError("model: {init_from: runs/a, init_layers: []}"),
            "configs/x.yaml: model.init_layers: must name something to load from model.init_from");
}

// Gymnasium's LunarLander-v3 arguments: gravity in (-12, 0) (its assertion), the powers in
// its recommended ranges, and only on the two LunarLander ids
TEST(ConfigErrors, LunarLanderVariantKeys) {
  const std::string lander = "env: {id: LunarLander-v3, ";
  EXPECT_EQ(ParseConfig(lander + "gravity: -5, enable_wind: true}", "x").env.gravity, -5.0);
  EXPECT_EQ(ParseError(lander + "gravity: -12}"), "configs/x.yaml: env.gravity: -12 is out of range (-12, 0)");
  EXPECT_EQ(ParseError(lander + "gravity: 0}"), "configs/x.yaml: env.gravity: 0 is out of range (-12, 0)");
  EXPECT_EQ(ParseError(lander + "wind_power: 25}"), "configs/x.yaml: env.wind_power: 25 is out of range [0, 20]");
  EXPECT_EQ(ParseError(lander + "turbulence_power: -1}"),
            "configs/x.yaml: env.turbulence_power: -1 is out of range [0, 2]");
  EXPECT_EQ(ParseError(lander + "enable_wind: maybe}"),
            "configs/x.yaml: env.enable_wind: expected true or false, got 'maybe'");
  EXPECT_EQ(ParseError("env: {enable_wind: true}"),
            "configs/x.yaml: env.enable_wind: applies to LunarLander-v3 and LunarLanderContinuous-v3 only (env.id is "
            "CartPole-v1)");
  EXPECT_EQ(ParseError("", {"env.gravity=-3"}),
            "--set env.gravity=-3: env.gravity: applies to LunarLander-v3 and LunarLanderContinuous-v3 only (env.id "
            "is CartPole-v1)");
  EXPECT_CONTAINS(ParseError(lander + "enable_wind: true, pixels: true}"), "env.pixels");
}

TEST(ConfigErrors, EvalKeys) {
  EXPECT_EQ(ParseError("eval: {episodes: 0}"), "configs/x.yaml: eval.episodes: 0 is out of range [1, 100000]");
  EXPECT_EQ(ParseError("eval: {every_steps: -5}"), "configs/x.yaml: eval.every_steps: -5 is out of range [0, inf)");
  EXPECT_EQ(ParseError("eval: {every_steps: 1.5}"), "configs/x.yaml: eval.every_steps: expected an integer, got '1.5'");
  EXPECT_EQ(ParseError("eval: {episode: 3}"), "configs/x.yaml: eval.episode: unknown key (did you mean eval.episodes?)");
  const Config c = ParseConfig("eval: {every_steps: 1e5, episodes: 20}", "x.yaml");
  EXPECT_EQ(c.eval.every_steps, 100000);
  EXPECT_EQ(c.eval.episodes, 20);
  EXPECT_EQ(Config{}.eval.every_steps, 0);
  EXPECT_EQ(Config{}.eval.episodes, 10);
}

TEST(ConfigErrors, OutOfRangeListElement) {
  EXPECT_EQ(ParseError("model: {hidden: [64, 0]}"), "configs/x.yaml: model.hidden[1]: 0 is out of range [1, 65536]");
}

TEST(ConfigErrors, EnumNotOneOf) {
  EXPECT_EQ(ParseError("optim:\n  lr_schedule: cosine\n"),
            "configs/x.yaml: optim.lr_schedule: 'cosine' is not one of constant, linear");
  EXPECT_EQ(ParseError("algo: ppo"), "configs/x.yaml: algo: 'ppo' is not one of a3c, acer, dqn, async_q, reinforce");
  EXPECT_EQ(ParseError("model: {activation: Tanh}"),
            "configs/x.yaml: model.activation: 'Tanh' is not one of relu, tanh (did you mean tanh?)");
}

TEST(ConfigErrors, AcerReplayMustHoldOneTrajectory) {
  EXPECT_EQ(ParseError("algo: acer\nacer: {t_max: 20, replay_capacity: 10}\n"),
            "configs/x.yaml: acer.replay_capacity: 10 is less than acer.t_max = 20 (the replay must hold one "
            "trajectory)");
  EXPECT_EQ(ParseError("acer: {replay_ratio: -1}\n"),
            "configs/x.yaml: acer.replay_ratio: -1 is out of range [0, 64]");
}

TEST(ConfigErrors, YamlSyntaxErrorNamesFileAndLine) {
  const std::string msg = ParseError("a3c:\n  t_max: 5\n  gamma: [0.9\noptim: {}\n");
  EXPECT_EQ(msg.rfind("configs/x.yaml:", 0), 0u) << msg;
  EXPECT_CONTAINS(msg, ": YAML syntax error: ");
  const std::string bad_indent = ParseError("a3c:\n  t_max: 5\n gamma: 0.9\n");
  EXPECT_EQ(bad_indent.rfind("configs/x.yaml:3:", 0), 0u) << bad_indent;
  EXPECT_CONTAINS(bad_indent, ": YAML syntax error: ");
}

TEST(ConfigErrors, TopLevelNotAMap) {
  EXPECT_EQ(ParseError("- a3c\n- optim\n"),
            "configs/x.yaml: expected a map of sections at the top level, got [a3c, optim]");
  EXPECT_EQ(ParseError("hello"), "configs/x.yaml: expected a map of sections at the top level, got 'hello'");
}

TEST(ConfigErrors, SectionNotAMap) {
  EXPECT_EQ(ParseError("a3c: 5"), "configs/x.yaml: a3c: expected a map of keys, got '5'");
}

TEST(ConfigErrors, DuplicateKey) {
  EXPECT_EQ(ParseError("a3c:\n  t_max: 5\n  t_max: 6\n"), "configs/x.yaml: a3c.t_max: duplicate key");
}

TEST(ConfigErrors, MissingFile) {
  EXPECT_EQ(InputErrorOf([] { LoadConfigFile("nope.yaml"); }),
            "cannot read config file 'nope.yaml': No such file or directory");
  EXPECT_EQ(InputErrorOf([] { LoadConfigFile(ASYNCRL_SOURCE_DIR); }),
            std::string("cannot read config file '") + ASYNCRL_SOURCE_DIR + "': Is a directory");
}

TEST(ConfigErrors, SetWithoutEquals) {
  EXPECT_EQ(ParseError("", {"a3c.t_max"}), "--set a3c.t_max: expected key.path=value, e.g. --set a3c.t_max=20");
  EXPECT_EQ(ParseError("", {"=5"}), "--set =5: expected key.path=value, e.g. --set a3c.t_max=20");
}

TEST(ConfigErrors, SetUnknownKey) {
  EXPECT_EQ(ParseError("", {"a3c.tmax=5"}), "--set a3c.tmax=5: a3c.tmax: unknown key (did you mean a3c.t_max?)");
  EXPECT_EQ(ParseError("", {"a3cc.t_max=5"}), "--set a3cc.t_max=5: a3cc.t_max: unknown key (did you mean a3c.t_max?)");
  EXPECT_EQ(ParseError("", {"a3c=5"}), "--set a3c=5: a3c: is a section; name one of its keys, e.g. a3c.t_max");
}

TEST(ConfigErrors, SetBadValue) {
  EXPECT_EQ(ParseError("", {"optim.lr=fast"}), "--set optim.lr=fast: optim.lr: expected a number, got 'fast'");
  EXPECT_EQ(ParseError("", {"model.hidden=[64,"})
                .rfind("--set model.hidden=[64,: model.hidden: cannot read value '[64,': ", 0),
            0u);
}

TEST(ConfigErrors, SetOutOfRangeNamesTheOverride) {
  EXPECT_EQ(ParseError("a3c: {gamma: 0.9}", {"a3c.gamma=2"}), "--set a3c.gamma=2: a3c.gamma: 2 is out of range [0, 1]");
}

TEST(ConfigErrors, CrossFieldLinearScheduleNeedsHorizon) {
  EXPECT_EQ(ParseError("optim: {lr_schedule: linear}"),
            "configs/x.yaml: optim.lr_schedule: linear needs a horizon: set "
            "optim.lr_anneal_steps or runtime.max_steps (both are 0)");
  EXPECT_NO_THROW(ParseConfig("optim: {lr_schedule: linear}", "x", {"runtime.max_steps=1e6"}));
  EXPECT_NO_THROW(ParseConfig("optim: {lr_schedule: linear, lr_anneal_steps: 10}", "x"));
}

TEST(ConfigErrors, CrossFieldMlpNeedsHiddenLayers) {
  EXPECT_EQ(ParseError("model: {hidden: []}"),
            "configs/x.yaml: model.hidden: must not be empty when model.torso is mlp (the "
            "mlp torso is its hidden layers)");
}

TEST(ConfigErrors, ValidateWithoutSourceNamesTheKey) {
  Config c;
  c.a3c.gamma = NAN;
  EXPECT_EQ(InputErrorOf([&] { Validate(c); }), "a3c.gamma: nan is not a finite number");
  c = Config{};
  c.runtime.target_return = INFINITY;
  EXPECT_EQ(InputErrorOf([&] { Validate(c); }), "runtime.target_return: inf is not a finite number or auto");
  c = Config{};
  c.model.init = "glorot";
  EXPECT_EQ(InputErrorOf([&] { Validate(c); }), "model.init: 'glorot' is not one of orthogonal, xavier, he");
}

TEST(ConfigErrors, LoadConfigFileNamesTheFile) {
  const std::string path = ::testing::TempDir() + "asyncrl_config_test.yaml";
  {
    std::ofstream out(path);
    out << "a3c:\n  tmax: 5\n";
  }
  EXPECT_EQ(InputErrorOf([&] { LoadConfigFile(path); }), path + ": a3c.tmax: unknown key (did you mean a3c.t_max?)");
  {
    std::ofstream out(path);
    out << "a3c:\n  t_max: 5\n";
  }
  EXPECT_EQ(LoadConfigFile(path, {"a3c.t_max=9"}).a3c.t_max, 9);
  std::remove(path.c_str());
}

// ---- docs/CONFIG.md ----

TEST(ConfigDocs, ReferenceNamesEveryKey) {
  const std::string md = ConfigReferenceMarkdown();
  const std::string text = ConfigReferenceText();
  for (const std::string& key : ConfigKeys()) {
    EXPECT_CONTAINS(md, "| `" + key + "` |");
    EXPECT_CONTAINS(text, "  " + key + " = ");
  }
  EXPECT_CONTAINS(md, "--set");
  EXPECT_CONTAINS(md, "`auto`");
}

// Fails when docs/CONFIG.md differs from the table; ASYNCRL_REGENERATE=1 rewrites it
// (scripts/gen_config_docs.sh).
TEST(ConfigDocs, ConfigMdIsUpToDate) {
  const std::string path = std::string(ASYNCRL_SOURCE_DIR) + "/docs/CONFIG.md";
  const std::string expected = ConfigReferenceMarkdown();
  const char* regenerate = std::getenv("ASYNCRL_REGENERATE");
  if (regenerate != nullptr && std::string(regenerate) == "1") {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << expected;
    ASSERT_TRUE(out.good()) << "cannot write " << path;
    return;
  }
  std::ifstream in(path, std::ios::binary);
  ASSERT_TRUE(in.good()) << path << " is missing; run scripts/gen_config_docs.sh";
  std::stringstream actual;
  actual << in.rdbuf();
  EXPECT_TRUE(actual.str() == expected) << path
                                        << " is out of date with the config table; run scripts/gen_config_docs.sh";
}

}  // namespace
}  // namespace asyncrl::io
