// Env plugins through the asyncrl binary: --plugin and env.plugins, asyncrl envs and
// check-env, resume and eval loading a run's plugins, and every bad plugin as one line,
// exit code 2 and no run directory. The plugins are tests/env/plugins/*.cc and the worked
// example's Pendulum-v1, built as MODULE libraries into ASYNCRL_TEST_PLUGIN_DIR.
#include <gtest/gtest.h>

#include "cli/cli_test_util.h"
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using asyncrl::cli_test::Outcome;
using asyncrl::cli_test::Slurp;

fs::path Scratch() {
  static const fs::path dir = asyncrl::cli_test::MakeScratch("asyncrl-plugin");
  return dir;
}

Outcome RunCli(const std::string& args) {
  const fs::path out = Scratch() / "stdout.txt", err = Scratch() / "stderr.txt";
  const std::string cmd =
      "{ " + std::string(ASYNCRL_CLI_PATH) + " " + args + "; } >" + out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

std::string Plugin(const std::string& name) { return std::string(ASYNCRL_TEST_PLUGIN_DIR) + "/" + name + ".so"; }

fs::path WriteFile(const std::string& name, const std::string& text) {
  const fs::path p = Scratch() / name;
  std::ofstream(p) << text;
  return p;
}

const char* kPendulum = "algo: a3c\nenv:\n  id: Pendulum-v1\nruntime:\n  threads: 1\n  max_steps: 2000\n";

struct BadPlugin {
  std::string name;
  std::string config;    // the config file's text
  std::string plugins;   // --plugin arguments
  std::string expected;  // in the one stderr line
};

class PluginBadInput : public ::testing::TestWithParam<BadPlugin> {};

TEST_P(PluginBadInput, OneLineExitCodeTwoNoRunDirectory) {
  const BadPlugin& c = GetParam();
  WriteFile("not_a_library.so", "this is a text file, not an ELF shared object\n");
  const fs::path config = WriteFile(c.name + ".yaml", c.config);
  const fs::path run_dir = Scratch() / ("run-" + c.name);
  const Outcome o = RunCli("train " + config.string() + " --quiet --run-dir " + run_dir.string() + " " + c.plugins);
  EXPECT_EQ(o.code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << "stderr was: " << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_FALSE(fs::exists(run_dir)) << run_dir;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, PluginBadInput,
    ::testing::Values(
        BadPlugin{"missing", kPendulum, "--plugin /no/such/plugin.so", "plugin '/no/such/plugin.so': no such file"},
        BadPlugin{"missing_in_config",
                  "env:\n  id: Pendulum-v1\n  plugins: [/no/such/config-plugin.so]\nruntime:\n  max_steps: 10\n", "",
                  "env.plugins: plugin '/no/such/config-plugin.so': no such file"},
        BadPlugin{"not_a_library", kPendulum, "--plugin " + (Scratch() / "not_a_library.so").string(),
                  "is not a loadable shared library"},
        BadPlugin{"no_entry_point", kPendulum, "--plugin " + Plugin("no_entry"),
                  "lacks the entry point asyncrl_plugin_abi_v1"},
        BadPlugin{"wrong_version", kPendulum, "--plugin " + Plugin("wrong_version"),
                  "was built for asyncrl 0.0.1 (gcc"},
        BadPlugin{"registers_an_existing_id", kPendulum, "--plugin " + Plugin("duplicate"),
                  "failed while registering: env id 'CartPole-v1' is already registered (built-in)"},
        BadPlugin{"throws_while_registering", kPendulum, "--plugin " + Plugin("throws"),
                  "failed while registering: the license server is unreachable"},
        BadPlugin{"unknown_id_after_loading", "env:\n  id: Pendulm-v1\n", "--plugin " + Plugin("pendulum"),
                  "env.id: unknown env id 'Pendulm-v1' (did you mean Pendulum-v1?)"},
        BadPlugin{"plugin_env_without_its_plugin", kPendulum, "", "unknown env id 'Pendulum-v1'"}),
    [](const auto& info) { return info.param.name; });

TEST(Plugins, TwoPluginsRegisteringOneIdAreRefusedNamingTheFirst) {
  const fs::path copy = Scratch() / "second" / "pendulum.so";
  fs::create_directories(copy.parent_path());
  fs::copy_file(Plugin("pendulum"), copy, fs::copy_options::overwrite_existing);
  const Outcome o = RunCli("envs --plugin " + Plugin("pendulum") + " --plugin " + copy.string());
  EXPECT_EQ(o.code, 2) << o.out << o.err;
  EXPECT_NE(
      o.err.find("env id 'Pendulum-v1' is already registered (" + fs::canonical(Plugin("pendulum")).string() + ")"),
      std::string::npos)
      << o.err;
  // the same file twice is loaded once
  const Outcome twice = RunCli("envs --plugin " + Plugin("pendulum") + " --plugin " + Plugin("pendulum"));
  EXPECT_EQ(twice.code, 0) << twice.err;
}

TEST(Plugins, WrongVersionNamesBothVersions) {
  const Outcome o = RunCli("envs --plugin " + Plugin("wrong_version"));
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("built for asyncrl 0.0.1"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("this is asyncrl 0."), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("0.x versions must agree in major and minor"), std::string::npos) << o.err;
}

TEST(Plugins, EnvsListsTheBuiltinsAndWithAPluginItsEnvs) {
  const Outcome plain = RunCli("envs");
  ASSERT_EQ(plain.code, 0) << plain.err;
  for (const char* id : {"CartPole-v1", "Acrobot-v1", "MountainCar-v0", "LunarLander-v3", "LunarLanderContinuous-v3",
                         "CarRacing-v3", "CarRacingDiscrete-v3"}) {
    EXPECT_NE(plain.out.find(id), std::string::npos) << id << " missing from:\n" << plain.out;
  }
  EXPECT_EQ(plain.out.find("Pendulum-v1"), std::string::npos) << plain.out;
  EXPECT_NE(
      plain.out.find("CartPole-v1                  Box(4)                 Discrete(2)               500       475  "
                     "built-in"),
      std::string::npos)
      << plain.out;

  const Outcome with = RunCli("envs --plugin " + Plugin("pendulum") + " --plugin " + Plugin("chain"));
  ASSERT_EQ(with.code, 0) << with.err;
  const std::string pendulum_line =
      "Pendulum-v1                  Box(3)                 Box(1) [-2, 2]            200"
      "      none  " +
      fs::canonical(Plugin("pendulum")).string();
  EXPECT_NE(with.out.find(pendulum_line), std::string::npos) << with.out;
  EXPECT_NE(with.out.find("mylab/Chain-v0"), std::string::npos) << with.out;  // a namespaced id
}

TEST(Plugins, CheckEnvPassesOnPluginEnvsAndFailsABrokenResetNamingTheStep) {
  for (const std::string id : {"Pendulum-v1", "mylab/Chain-v0"}) {
    const Outcome o =
        RunCli("check-env " + id + " --plugin " + Plugin("pendulum") + " --plugin " + Plugin("chain") + " --steps 600");
    EXPECT_EQ(o.code, 0) << o.out << o.err;
    EXPECT_NE(o.out.find(id + ": 10 of 10 checks passed"), std::string::npos) << o.out;
  }
  const Outcome broken = RunCli("check-env mylab/BrokenReset-v0 --plugin " + Plugin("chain"));
  EXPECT_EQ(broken.code, 1) << broken.out << broken.err;
  EXPECT_NE(broken.out.find("pass  seeded_reset"), std::string::npos) << broken.out;
  EXPECT_NE(broken.out.find("FAIL  same_seed_same_trajectory"), std::string::npos) << broken.out;
  EXPECT_NE(broken.out.find("differ at step 40 (after its reset): observation element 0"), std::string::npos)
      << broken.out;

  const Outcome builtin = RunCli("check-env CartPole-v1 --steps 500");
  EXPECT_EQ(builtin.code, 0) << builtin.out;
  const Outcome unknown = RunCli("check-env Pendulum-v1");
  EXPECT_EQ(unknown.code, 2);
  EXPECT_NE(unknown.err.find("unknown env id 'Pendulum-v1'"), std::string::npos) << unknown.err;
}

// train through a plugin; config.yaml records its absolute path; resume and eval load it
// from there, and say so when it has gone
TEST(Plugins, ResumeAndEvalLoadTheRunsPluginsAndAMissingOneIsExitTwo) {
  const fs::path copy = Scratch() / "copied" / "pendulum.so";
  fs::create_directories(copy.parent_path());
  fs::copy_file(Plugin("pendulum"), copy, fs::copy_options::overwrite_existing);
  const fs::path config = WriteFile("pendulum.yaml", kPendulum);
  const fs::path run = Scratch() / "pendulum-run";
  const std::string relative = fs::relative(copy).string();  // recorded absolute all the same
  const Outcome train =
      RunCli("train " + config.string() + " --quiet --run-dir " + run.string() + " --plugin " + relative);
  ASSERT_EQ(train.code, 0) << train.out << train.err;
  const std::string resolved = Slurp(run / "config.yaml");
  EXPECT_NE(resolved.find("plugins: [" + fs::canonical(copy).string() + "]"), std::string::npos) << resolved;

  const Outcome resume = RunCli("resume " + run.string() + " --quiet --max-steps 3000");
  EXPECT_EQ(resume.code, 0) << resume.out << resume.err;
  const Outcome eval = RunCli("eval " + run.string() + " --episodes 2 --quiet");
  EXPECT_EQ(eval.code, 0) << eval.out << eval.err;
  EXPECT_NE(eval.out.find("a3c on Pendulum-v1"), std::string::npos) << eval.out;

  fs::remove(copy);
  const std::string before = Slurp(run / "checkpoints" / "latest");
  const Outcome resume_missing = RunCli("resume " + run.string() + " --quiet --max-steps 4000");
  EXPECT_EQ(resume_missing.code, 2) << resume_missing.out << resume_missing.err;
  EXPECT_NE(resume_missing.err.find("env.plugins: plugin '" + fs::weakly_canonical(copy).string() + "': no such file"),
            std::string::npos)
      << resume_missing.err;
  EXPECT_EQ(Slurp(run / "checkpoints" / "latest"), before);
  const Outcome eval_missing = RunCli("eval " + run.string() + " --episodes 1");
  EXPECT_EQ(eval_missing.code, 2) << eval_missing.out << eval_missing.err;
  EXPECT_NE(eval_missing.err.find("no such file"), std::string::npos) << eval_missing.err;
}

}  // namespace
