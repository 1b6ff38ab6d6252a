// The asyncrl binary as a user meets it: bad input gives one clear line on stderr, exit
// code 2 and no run directory.
#include <gtest/gtest.h>

#include "cli/cli_test_util.h"

#include <algorithm>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "asyncrl/util/build_info.h"

namespace {

namespace fs = std::filesystem;

using asyncrl::cli_test::Outcome;
using asyncrl::cli_test::Slurp;

fs::path Scratch() {
  static const fs::path dir = asyncrl::cli_test::MakeScratch("asyncrl-cli");
  return dir;
}

// `env` is put before the command, e.g. "ASYNCRL_PYTHON=/bin/false"
Outcome RunCommand(const std::string& command, const std::string& env = "") {
  const fs::path out = Scratch() / "stdout.txt", err = Scratch() / "stderr.txt";
  const std::string cmd = "{ " + env + (env.empty() ? "" : " ") + command + "; } >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  Outcome o;
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  o.out = Slurp(out);
  o.err = Slurp(err);
  return o;
}

Outcome RunCli(const std::string& args, const std::string& env = "") {
  return RunCommand(std::string(ASYNCRL_CLI_PATH) + " " + args, env);
}

Outcome RunPlotRun(const std::string& args) {
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  return RunCommand(python + " " + std::string(ASYNCRL_SOURCE_DIR) + "/scripts/plot_run.py " + args);
}

fs::path WriteConfig(const std::string& name, const std::string& text) {
  const fs::path p = Scratch() / name;
  std::ofstream(p) << text;
  return p;
}

const char* kGood = "algo: a3c\nenv:\n  id: CartPole-v1\nruntime:\n  threads: 1\n  max_steps: 100\n";

struct BadCase {
  std::string name;
  std::string config_text;  // empty: use kGood
  std::string extra_args;
  std::string expected;  // substring of the one stderr line
};

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, OneLineExitCodeTwoNoRunDirectory) {
  const BadCase& c = GetParam();
  const fs::path config = c.config_text == "<missing>" ? Scratch() / "does-not-exist.yaml"
                                                        : WriteConfig(c.name + ".yaml", c.config_text.empty() ? kGood : c.config_text);
  const fs::path run_dir = Scratch() / ("run-" + c.name);
  std::string run_dir_arg = "--run-dir " + run_dir.string();
  if (c.extra_args.find("--run-dir") != std::string::npos) run_dir_arg.clear();
  const Outcome o = RunCli("train " + config.string() + " --quiet " + run_dir_arg + " " + c.extra_args);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << "stderr was: " << o.err;
  // one line (CLI11's own errors add a hint line about --help)
  EXPECT_LE(std::count(o.err.begin(), o.err.end(), '\n'), 2) << o.err;
  EXPECT_FALSE(fs::exists(run_dir)) << run_dir;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, BadInput,
    ::testing::Values(
        BadCase{"missing_file", "<missing>", "", "does-not-exist.yaml"},
        BadCase{"unknown_key", "a3c:\n  tmax: 5\n", "", "did you mean a3c.t_max"},
        BadCase{"unknown_section", "a3cc:\n  t_max: 5\n", "", "did you mean a3c"},
        BadCase{"wrong_type", "optim:\n  lr: fast\n", "", "optim.lr"},
        BadCase{"out_of_range", "a3c:\n  gamma: 1.5\n", "", "a3c.gamma"},
        BadCase{"bad_enum", "optim:\n  lr_schedule: cosine\n", "", "constant, linear"},
        BadCase{"yaml_syntax", "a3c:\n  t_max: [5\n", "", "YAML syntax error"},
        BadCase{"not_a_map", "- 1\n- 2\n", "", "expected a map of sections"},
        BadCase{"hidden_type", "model:\n  hidden: wide\n", "", "model.hidden"},
        BadCase{"zero_threads", "", "--threads 0", "runtime.threads"},
        BadCase{"unknown_env", "env:\n  id: CartPol-v1\n", "",
                "env.id: unknown env id 'CartPol-v1' (did you mean CartPole-v1?)"},
        BadCase{"cnn_on_vector", "model:\n  torso: nature_cnn\n", "", "nature_cnn"},
        BadCase{"set_without_value", "", "--set a3c.t_max", "a3c.t_max"},
        BadCase{"set_unknown_key", "", "--set optim.learning_rate=0.1", "optim.learning_rate"},
        BadCase{"eval_episodes_zero", "", "--set eval.episodes=0", "eval.episodes: 0 is out of range [1, 100000]"},
        BadCase{"eval_every_negative", "eval:\n  every_steps: -1000\n", "", "eval.every_steps: -1000 is out of range"},
        BadCase{"eval_every_fraction", "", "--set eval.every_steps=0.5", "eval.every_steps: expected an integer"},
        BadCase{"unwritable_run_dir", "", "--run-dir /proc/asyncrl-cannot-write", "/proc/asyncrl-cannot-write"},
        BadCase{"lander_gravity", "env:\n  id: LunarLander-v3\n  gravity: -12.5\n", "",
                "env.gravity: -12.5 is out of range (-12, 0)"},
        BadCase{"lander_wind_power", "env:\n  id: LunarLander-v3\n  enable_wind: true\n", "--set env.wind_power=30",
                "env.wind_power: 30 is out of range [0, 20]"},
        BadCase{"wind_on_cartpole", "", "--set env.enable_wind=true",
                "env.enable_wind: applies to LunarLander-v3 and LunarLanderContinuous-v3 only"},
        BadCase{"init_from_missing", "", "--init-from /nonexistent/asyncrl-run",
                "model.init_from: '/nonexistent/asyncrl-run' does not exist"},
        BadCase{"freeze_without_init_from", "", "--set model.freeze=[torso.0]", "model.freeze"}),
    [](const auto& info) { return info.param.name; });

TEST(Cli, HelpListsEverySubcommand) {
  const Outcome o = RunCli("--help");
  EXPECT_EQ(o.code, 0);
  for (const char* sub : {"train", "resume", "eval", "report", "scale", "inspect", "config", "bench", "envs",
                          "check-env"}) {
    EXPECT_NE(o.out.find(sub), std::string::npos) << sub << " missing from:\n" << o.out;
  }
}

// `asyncrl config` lists every key with its default; a prefix narrows the list, and one
// that names no key is bad input.
TEST(Cli, ConfigListsEveryKeyWithItsDefault) {
  const Outcome all = RunCli("config");
  EXPECT_EQ(all.code, 0) << all.err;
  for (const char* line :
       {"  algo = a3c  (", "  dqn.anneal_from = start  (", "  optim.lr = ", "  runtime.threads = 16  ("}) {
    EXPECT_NE(all.out.find(line), std::string::npos) << line << " missing from:\n" << all.out;
  }
  const Outcome dqn = RunCli("config dqn.eps");
  EXPECT_EQ(dqn.code, 0) << dqn.err;
  EXPECT_NE(dqn.out.find("  dqn.epsilon_final = 0.1  ("), std::string::npos) << dqn.out;
  EXPECT_EQ(dqn.out.find("optim.lr"), std::string::npos) << dqn.out;
  const Outcome none = RunCli("config nosuch");
  EXPECT_EQ(none.code, 2);
  EXPECT_EQ(none.out, "");
  EXPECT_NE(none.err.find("no key starts with 'nosuch'"), std::string::npos) << none.err;
}

TEST(Cli, ScaleBadThreadListOrMissingConfigIsOneLineAndExitTwo) {
  const fs::path config = WriteConfig("scale-good.yaml", kGood);
  const fs::path out = Scratch() / "scale-out";
  for (const std::string& args : {"scale " + config.string() + " --threads 0,x --out " + out.string(),
                                  "scale " + config.string() + " --threads 1,,2 --out " + out.string(),
                                  "scale " + (Scratch() / "no-such.yaml").string() + " --out " + out.string()}) {
    const Outcome o = RunCli(args);
    EXPECT_EQ(o.code, 2) << args;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_TRUE(o.err.find("--threads") != std::string::npos || o.err.find("no-such.yaml") != std::string::npos)
        << o.err;
    EXPECT_FALSE(fs::exists(out)) << args;
  }
  // issue 25's flags: a value out of range names the flag, one line, exit 2, nothing created
  for (const std::string& flag : {"--repeats 0", "--quiet-machine --retries -1", "--quiet-machine --quiet-wait -1"}) {
    const Outcome o = RunCli("scale " + config.string() + " " + flag + " --out " + out.string());
    EXPECT_EQ(o.code, 2) << flag;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find(flag.substr(flag.rfind("--"), flag.rfind(' ') - flag.rfind("--"))), std::string::npos)
        << o.err;
    EXPECT_FALSE(fs::exists(out)) << flag;
  }
}

TEST(Cli, NoSubcommandIsBadInput) {
  const Outcome o = RunCli("");
  EXPECT_EQ(o.code, 2);
}

TEST(Cli, TrainWritesTheRunDirectoryAndSaysWhere) {
  const fs::path config = WriteConfig("good.yaml", kGood);
  const fs::path run_dir = Scratch() / "run-good";
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run_dir.string());
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("run directory: " + run_dir.string()), std::string::npos) << o.out;
  for (const char* f : {"config.yaml", "metrics.csv", "episodes.csv", "summary.json", "curves.png", "report.md"}) {
    EXPECT_TRUE(fs::exists(run_dir / f)) << f;
    EXPECT_NE(o.out.find(f), std::string::npos) << f;
  }
}

}  // namespace

namespace {

// A small finished run to damage in various ways.
fs::path FinishedRun(const std::string& name, const std::string& env = "CartPole-v1") {
  const fs::path config = WriteConfig(name + ".yaml", "env:\n  id: " + env +
                                                          "\nmodel:\n  hidden: [16]\nruntime:\n  threads: 2\n"
                                                          "  max_steps: 3000\n");
  const fs::path run = Scratch() / name;
  fs::remove_all(run);
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run.string());
  EXPECT_EQ(o.code, 0) << o.err;
  return run;
}

fs::path OnlyCheckpoint(const fs::path& run) {
  fs::path only;
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    if (e.path().extension() == ".bin") only = e.path();
  }
  return only;
}

// `asyncrl inspect` prints the provenance the checkpoint recorded: this build, this machine
TEST(Cli, InspectPrintsTheBuildAndMachineThatWroteTheCheckpoint) {
  const fs::path run = FinishedRun("inspect-provenance");
  const Outcome o = RunCli("inspect " + run.string());
  ASSERT_EQ(o.code, 0) << o.err;
  const asyncrl::Provenance& p = asyncrl::ThisBuild();
  for (const std::string& line :
       {std::string("format: 2"), "version: " + p.version, "git_commit: " + p.git_commit,
        std::string("git_dirty: ") + (p.git_dirty ? "true" : "false"), "compiler: " + p.compiler,
        "compiler_flags: " + p.compiler_flags, "cpu_model: " + p.cpu_model, "nproc: " + std::to_string(p.nproc)}) {
    EXPECT_NE(o.out.find(line + "\n"), std::string::npos) << line << "\n" << o.out;
  }
  // the same build and CPU: no note, unless the tree was dirty (nothing then says the
  // uncommitted changes of the two builds were the same)
  if (p.git_dirty) {
    EXPECT_NE(o.out.find("note: another build or CPU than the checkpoint's: commit "), std::string::npos) << o.out;
  } else {
    EXPECT_EQ(o.out.find("note:"), std::string::npos) << o.out;
  }
  EXPECT_NE(o.out.find("worker/0"), std::string::npos) << o.out;  // how each section is stored
}

std::string Listing(const fs::path& run) {
  std::string out;
  for (const auto& e : fs::recursive_directory_iterator(run)) {
    out += e.path().string() + " ";
    if (e.is_regular_file()) out += Slurp(e.path());
    out += "\n";
  }
  return out;
}

struct Damage {
  std::string name;
  std::string expected;  // in the one stderr line
};

class ResumeBadInput : public ::testing::TestWithParam<Damage> {};

TEST_P(ResumeBadInput, OneLineExitCodeTwoNothingWritten) {
  const Damage& d = GetParam();
  fs::path run = FinishedRun("resume-" + d.name);
  if (d.name == "missing_dir") {
    run = Scratch() / "no-such-run";
  } else if (d.name == "empty_dir") {
    fs::remove_all(run);
    fs::create_directories(run);
  } else if (d.name == "other_env") {
    // the checkpoint of an Acrobot run put into a CartPole run
    const fs::path other = FinishedRun("resume-other-src", "Acrobot-v1");
    const fs::path mine = OnlyCheckpoint(run);
    fs::copy_file(OnlyCheckpoint(other), mine, fs::copy_options::overwrite_existing);
  } else {
    const fs::path ckpt = OnlyCheckpoint(run);
    std::string bytes = Slurp(ckpt);
    if (d.name == "truncated") bytes.resize(bytes.size() / 2);
    if (d.name == "flipped") bytes[bytes.size() / 2] ^= 0x10;
    if (d.name == "wrong_magic") bytes[1] = 'Z';
    if (d.name == "newer_format") bytes[8] = 9;
    std::ofstream(ckpt, std::ios::binary | std::ios::trunc) << bytes;
  }
  const std::string before = fs::exists(run) ? Listing(run) : "";
  const Outcome o = RunCli("resume " + run.string() + " --quiet");
  EXPECT_EQ(o.code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find(d.expected), std::string::npos) << "stderr was: " << o.err;
  EXPECT_LE(std::count(o.err.begin(), o.err.end(), '\n'), 3) << o.err;  // banner, skipped file, the error
  EXPECT_EQ(fs::exists(run) ? Listing(run) : "", before) << "resume changed the run directory";
}

INSTANTIATE_TEST_SUITE_P(Cli, ResumeBadInput,
                         ::testing::Values(Damage{"missing_dir", "does not exist"}, Damage{"empty_dir", "is empty"},
                                           Damage{"truncated", "no valid checkpoint"},
                                           Damage{"flipped", "fails its CRC-32"},
                                           Damage{"wrong_magic", "wrong magic"},
                                           Damage{"newer_format", "newer asyncrl (format 9"},
                                           Damage{"other_env", "env.id"}),
                         [](const auto& info) { return info.param.name; });

// Ctrl-C: a checkpoint, the resume command, exit code 130; the resumed run reaches the target.
TEST(Cli, InterruptWritesACheckpointAndTheResumedRunSolves) {
  const fs::path run = Scratch() / "interrupted";
  fs::remove_all(run);
  const std::string config = std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml";
  // SIGINT only once the run is training: a background job of a non-interactive shell starts
  // with SIGINT ignored until asyncrl installs its handler, so a signal sent during a slow
  // start (a loaded machine) would be lost. The first metrics row is written after that.
  const std::string metrics = (run / "metrics.csv").string();
  const Outcome o = RunCli("train " + config + " --threads 2 --plain --run-dir " + run.string() +
                           " --set runtime.stop_on_target=false & p=$!; for i in $(seq 600); do "
                           "[ -f " + metrics + " ] && [ \"$(wc -l < " + metrics + ")\" -ge 2 ] && break; sleep 0.05; done; "
                           "sleep 0.3; kill -INT $p; wait $p");
  EXPECT_EQ(o.code, 130) << o.err;
  EXPECT_NE(o.out.find("to continue: asyncrl resume " + run.string()), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("checkpoint: " + run.string() + "/checkpoints/ckpt-"), std::string::npos) << o.out;
  const Outcome r = RunCli("resume " + run.string() + " --quiet --target-return 475");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("solved"), std::string::npos) << r.out;
  EXPECT_NE(Slurp(run / "summary.json").find("\"resumed\": true"), std::string::npos);
}

}  // namespace

namespace {

// `asyncrl eval` and `asyncrl report` as a user meets them.
// --init-from against trained runs: the bad cases are one line, exit code 2, no run directory
struct TransferCase {
  std::string name;
  std::string source_env;  // of the source run (hidden [16])
  std::string args;
  std::string expected;  // in the one stderr line
};

class TransferBadInput : public ::testing::TestWithParam<TransferCase> {};

TEST_P(TransferBadInput, OneLineExitCodeTwoNoRunDirectory) {
  const TransferCase& c = GetParam();
  const fs::path source = FinishedRun("transfer-src-" + c.name, c.source_env);
  const fs::path config = WriteConfig("transfer-" + c.name + ".yaml",
                                      "env:\n  id: CartPole-v1\nmodel:\n  hidden: [16]\nruntime:\n  threads: 1\n"
                                      "  max_steps: 100\n");
  const fs::path run = Scratch() / ("transfer-run-" + c.name);
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run.string() + " --init-from " +
                           source.string() + " " + c.args);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << "stderr was: " << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_FALSE(fs::exists(run)) << run;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, TransferBadInput,
    ::testing::Values(
        // Acrobot's 6 observations and 3 actions: neither layer has CartPole's shape
        TransferCase{"nothing_matches", "Acrobot-v1", "",
                     "model.init_layers: [all] matches no layer of the source network"},
        TransferCase{"named_shape_differs", "Acrobot-v1", "--set model.init_layers=[head]",
                     "model.init_layers: head is policy_value(2) 16->3 (51 params) here but policy_value(3) 16->4 (68 "
                     "params) in the source"},
        TransferCase{"unknown_layer", "CartPole-v1", "--set model.init_layers=[torso.3]",
                     "model.init_layers: 'torso.3' is no layer of this network"},
        TransferCase{"frozen_not_loaded", "CartPole-v1", "--set model.init_layers=torso --set model.freeze=[head]",
                     "model.freeze: head is frozen but not loaded from model.init_from"}),
    [](const auto& info) { return info.param.name; });

TEST(Cli, TrainInitFromPrintsOneLinePerLayerAndRecordsTheSource) {
  const fs::path source = FinishedRun("transfer-good-src");
  const fs::path config = WriteConfig("transfer-good.yaml",
                                      "env:\n  id: CartPole-v1\nmodel:\n  hidden: [16]\n"
                                      "runtime:\n  threads: 1\n  max_steps: 200\n");
  const fs::path run = Scratch() / "transfer-good-run";
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run.string() + " --init-from " +
                           source.string() + " --set model.init_layers=torso");
  ASSERT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.err.find("asyncrl: init from transfer-good-src ("), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("asyncrl: init torso.0  linear 4->16 (80 params): loaded\n"), std::string::npos) << o.err;
  EXPECT_NE(
      o.err.find("asyncrl: init head  policy_value(2) 16->3 (51 params): kept fresh (not in model.init_layers)\n"),
      std::string::npos)
      << o.err;
  EXPECT_NE(Slurp(run / "config.yaml").find("  init_from: " + (source / "checkpoints").string()), std::string::npos);
  EXPECT_NE(Slurp(run / "summary.json").find("\"init_from_run\": \"transfer-good-src\""), std::string::npos);
}

TEST(Cli, EvalPrintsEpisodesAndStatisticsAndWritesEvalJsonAndAVideo) {
  const fs::path run = FinishedRun("eval-good");
  const fs::path video = Scratch() / "eval-good.avi";
  const Outcome o = RunCli("eval " + run.string() + " --episodes 3 --video " + video.string());
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  for (const char* s : {"checkpoint: ", "episode   1  return", "episode   3  return", "policy: greedy: argmax of pi",
                        "return: mean ", "over 3 episodes", "video: ", "Motion JPEG (MJPG), 600x400, 50 fps",
                        "eval.json: "}) {
    EXPECT_NE(o.out.find(s), std::string::npos) << s << " missing from:\n" << o.out;
  }
  EXPECT_TRUE(fs::exists(video));
  const std::string json = Slurp(run / "eval.json");
  EXPECT_NE(json.find("\"episodes\": 3"), std::string::npos) << json;
  EXPECT_NE(json.find("\"mode\": \"greedy\""), std::string::npos) << json;
  // a checkpoint file: no eval.json unless asked
  fs::remove(run / "eval.json");
  const Outcome f = RunCli("eval " + OnlyCheckpoint(run).string() + " --episodes 2 --sample --quiet");
  EXPECT_EQ(f.code, 0) << f.err;
  EXPECT_NE(f.out.find("policy: sampled from pi"), std::string::npos) << f.out;
  EXPECT_EQ(f.out.find("episode   1"), std::string::npos) << "--quiet" << f.out;
  EXPECT_FALSE(fs::exists(run / "eval.json"));
}

struct EvalBad {
  std::string name;
  std::string args;      // after "eval <run>"; <run> is replaced per case
  std::string expected;  // in the one stderr line
};

class EvalBadInput : public ::testing::TestWithParam<EvalBad> {};

TEST_P(EvalBadInput, OneLineExitCodeTwoNothingWritten) {
  static const fs::path source = FinishedRun("eval-bad-source");
  const EvalBad& c = GetParam();
  const fs::path run = Scratch() / ("eval-bad-" + c.name);
  fs::remove_all(run);
  fs::copy(source, run, fs::copy_options::recursive);
  std::string target = run.string();
  if (c.name == "missing_path") target = (Scratch() / "no-such-run").string();
  if (c.name == "no_checkpoint") fs::remove_all(run / "checkpoints");
  if (c.name == "empty_checkpoints") {
    for (const auto& e : fs::directory_iterator(run / "checkpoints")) fs::remove(e.path());
  }
  if (c.name == "corrupt_checkpoint" || c.name == "corrupt_in_run") {
    const fs::path ckpt = OnlyCheckpoint(run);
    std::string bytes = Slurp(ckpt);
    bytes[bytes.size() / 2] ^= 0x10;
    std::ofstream(ckpt, std::ios::binary | std::ios::trunc) << bytes;
    if (c.name == "corrupt_checkpoint") target = ckpt.string();
  }
  std::string args = c.args;
  const std::string video = (Scratch() / ("eval-bad-" + c.name + ".mp4")).string();
  if (const size_t at = args.find("<video>"); at != std::string::npos) args.replace(at, 7, video);
  const std::string before = Listing(run);
  const Outcome o = RunCli("eval " + target + " " + args);
  EXPECT_EQ(o.code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << "stderr was: " << o.err;
  // one line: CLI11's own errors add a hint about --help; a damaged newest checkpoint is
  // reported while skipping it
  EXPECT_LE(std::count(o.err.begin(), o.err.end(), '\n'), 2) << o.err;
  EXPECT_EQ(o.err.find("OpenCV"), std::string::npos) << "OpenCV's own complaints leaked: " << o.err;
  EXPECT_EQ(Listing(run), before) << "eval changed the run directory";
  EXPECT_FALSE(fs::exists(video));
  for (const auto& e : fs::directory_iterator(Scratch())) {
    EXPECT_EQ(e.path().filename().string().find(".partial-"), std::string::npos) << e.path();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cli, EvalBadInput,
    ::testing::Values(
        EvalBad{"missing_path", "", "does not exist"},
        EvalBad{"no_checkpoint", "", "has no checkpoints/"},
        EvalBad{"empty_checkpoints", "", "no checkpoint in"},
        EvalBad{"corrupt_checkpoint", "", "fails its CRC-32"},
        EvalBad{"corrupt_in_run", "", "no valid checkpoint"},
        EvalBad{"zero_episodes", "--episodes 0", "--episodes must be at least 1, got 0"},
        EvalBad{"two_modes", "--greedy --sample", "exclude each other"},
        EvalBad{"bad_epsilon", "--epsilon 2", "--epsilon"},
        EvalBad{"unwritable_video", "--video /proc/asyncrl-cannot-write.mp4", "/proc/asyncrl-cannot-write.mp4"},
        EvalBad{"missing_video_folder", "--video /nonexistent-asyncrl/v.mp4", "does not exist"},
        EvalBad{"bad_codec", "--video <video> --codec ZZZZ", "tried ZZZZ"},
        EvalBad{"bad_extension", "--video out.gif", "unknown extension '.gif'"},
        EvalBad{"unwritable_json", "--json /proc/asyncrl-cannot-write.json", "/proc/asyncrl-cannot-write.json"},
        EvalBad{"unwritable_json_with_video", "--video <video> --json /proc/x/eval.json", "/proc/x/eval.json"}),
    [](const auto& info) { return info.param.name; });

TEST(Cli, ReportWritesCurvesAndReportMd) {
  const fs::path run = FinishedRun("report-good");
  const Outcome o = RunCli("report " + run.string());
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("curves: " + (run / "curves.png").string()), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("report: " + (run / "report.md").string()), std::string::npos) << o.out;
  EXPECT_GT(fs::file_size(run / "curves.png"), 1000u);
  EXPECT_NE(Slurp(run / "report.md").find("# Run report: report-good"), std::string::npos);
}

TEST(Cli, ReportOfAMissingOrForeignDirectoryIsBadInput) {
  const Outcome missing = RunCli("report " + (Scratch() / "no-such-run").string());
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("does not exist"), std::string::npos) << missing.err;
  const fs::path foreign = Scratch() / "not-a-run";
  fs::create_directories(foreign);
  const Outcome o = RunCli("report " + foreign.string());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("no episodes.csv"), std::string::npos) << o.err;
  EXPECT_TRUE(fs::is_empty(foreign));
}

// Without Python or matplotlib, training still succeeds: one line says why there is no
// curves.png, and report.md is written.
TEST(Cli, TrainWithoutMatplotlibSucceedsAndSaysWhyThereAreNoCurves) {
  const fs::path config = WriteConfig("no-python.yaml", kGood);
  const fs::path run_dir = Scratch() / "run-no-python";
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run_dir.string(),
                           "ASYNCRL_PYTHON=/nonexistent-asyncrl/python3");
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 2) << o.err;  // the train line and this one
  EXPECT_NE(o.err.find("asyncrl: curves.png was not drawn: /nonexistent-asyncrl/python3 "), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(run_dir / "curves.png"));
  EXPECT_NE(Slurp(run_dir / "report.md").find("curves.png was not drawn"), std::string::npos);
}

TEST(Cli, TrainWithEvalEveryStepsWritesEvalCsv) {
  const fs::path config = WriteConfig("eval-on.yaml", kGood);
  const fs::path run_dir = Scratch() / "run-eval-on";
  const Outcome o = RunCli("train " + config.string() + " --quiet --max-steps 3000 --run-dir " + run_dir.string() +
                           " --set eval.every_steps=1000 --set eval.episodes=2");
  EXPECT_EQ(o.code, 0) << o.err;
  const std::string csv = Slurp(run_dir / "eval.csv");
  EXPECT_EQ(csv.rfind("global_steps,wall_s,due_steps,episodes,mean_return,", 0), 0u) << csv;
  EXPECT_NE(csv.find(",3000,2,"), std::string::npos) << "no row for the multiple 3000:\n" << csv;
  EXPECT_NE(o.out.find("eval.csv"), std::string::npos) << o.out;
  EXPECT_NE(Slurp(run_dir / "report.md").find("During training (`eval.csv`"), std::string::npos);
}

TEST(Cli, PlotRunRejectsWhatIsNotARunDirectoryWithExitTwo) {
  const fs::path foreign = Scratch() / "plot-not-a-run";
  fs::create_directories(foreign);
  for (const fs::path& p : {foreign, Scratch() / "plot-no-such-dir"}) {
    const Outcome o = RunPlotRun(p.string());
    EXPECT_EQ(o.code, 2) << o.out << o.err;
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
    EXPECT_NE(o.err.find("is not a run directory"), std::string::npos) << o.err;
  }
  EXPECT_TRUE(fs::is_empty(foreign));
}

TEST(Cli, PlotRunOverlaysTwoRuns) {
  const fs::path a = FinishedRun("plot-a"), b = FinishedRun("plot-b");
  const fs::path out = Scratch() / "plot-overlay.png";
  const Outcome o = RunPlotRun(a.string() + " " + b.string() + " --out " + out.string());
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("curves: " + out.string()), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("2 runs"), std::string::npos) << o.out;
  EXPECT_GT(fs::file_size(out), 20000u);
  // the PNG signature
  EXPECT_EQ(Slurp(out).substr(0, 8), std::string("\x89PNG\r\n\x1a\n"));
}

// --columns picks the panels after the two return panels; an unknown column is one line
// naming it, exit 2, nothing written.
TEST(Cli, PlotRunColumnsSelectsPanelsAndRejectsUnknownOnes) {
  const fs::path a = FinishedRun("plot-columns");
  const fs::path out = Scratch() / "plot-columns.png";
  const Outcome some = RunPlotRun(a.string() + " --columns entropy,value_loss --out " + out.string());
  EXPECT_EQ(some.code, 0) << some.err;
  EXPECT_NE(some.out.find("(4 panels"), std::string::npos) << some.out;
  const Outcome none = RunPlotRun(a.string() + " --columns '' --out " + out.string());
  EXPECT_EQ(none.code, 0) << none.err;
  EXPECT_NE(none.out.find("(2 panels"), std::string::npos) << none.out;
  fs::remove(out);
  const Outcome bad = RunPlotRun(a.string() + " --columns entropy,nope --out " + out.string());
  EXPECT_EQ(bad.code, 2) << bad.out << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_NE(bad.err.find("no column nope"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(out));
}

// plot_run.py started with a python3 that has no matplotlib (here /usr/bin/python3 -S, which
// does not see the system's packages, as a virtualenv or pyenv python3 does not) runs itself
// again with /usr/bin/python3; without matplotlib there too it says so in one line, exit 1.
TEST(Cli, PlotRunWithoutMatplotlibRunsAgainWithTheSystemPython) {
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  const fs::path a = FinishedRun("plot-reexec");
  const fs::path out = Scratch() / "plot-reexec.png";
  const std::string script = std::string(ASYNCRL_SOURCE_DIR) + "/scripts/plot_run.py ";
  const Outcome o = RunCommand("/usr/bin/python3 -S " + script + a.string() + " --out " + out.string());
  EXPECT_EQ(o.code, 0) << o.err;
  EXPECT_NE(o.out.find("curves: " + out.string()), std::string::npos) << o.out;
  EXPECT_TRUE(fs::exists(out));
  fs::remove(out);
  // as if /usr/bin/python3 had been tried already: the one line, nothing drawn
  const Outcome none = RunCommand("/usr/bin/python3 -S " + script + a.string() + " --out " + out.string(),
                                  "ASYNCRL_PLOT_RUN_FIRST_PYTHON=/venv/bin/python3");
  EXPECT_EQ(none.code, 1) << none.out << none.err;
  EXPECT_EQ(std::count(none.err.begin(), none.err.end(), '\n'), 1) << none.err;
  EXPECT_NE(none.err.find("matplotlib is not installed for /venv/bin/python3 nor /usr/bin/python3"),
            std::string::npos) << none.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
