// The command line on ALE ids (include/asyncrl/env/ale.h): a short A3C run on Tetris with
// the shipped Pong config that checkpoints and resumes, and bad ROMs and ids as one line
// and exit code 2. Built only when CMake finds the ALE; skipped without the Tetris ROM.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "cli/cli_test_util.h"

namespace asyncrl {
namespace {

namespace fs = std::filesystem;
using cli_test::Outcome;
using cli_test::Slurp;

const fs::path& Scratch() {
  static const fs::path d = cli_test::MakeScratch("asyncrl-ale-cli-test");
  return d;
}

const std::string kRoms = ASYNCRL_ALE_TEST_ROMS;

Outcome RunCli(const std::string& args, const std::string& env = "") {
  const fs::path out = Scratch() / "stdout.txt", err = Scratch() / "stderr.txt";
  const std::string cmd = "{ " + env + (env.empty() ? "" : " ") + std::string(ASYNCRL_CLI_PATH) + " " + args + "; } >" +
                          out.string() + " 2>" + err.string();
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Slurp(out), Slurp(err)};
}

std::string PongConfig() { return std::string(ASYNCRL_SOURCE_DIR) + "/configs/pong_a3c.yaml"; }

class AleCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kRoms + "/tetris.bin")) GTEST_SKIP() << "no " << kRoms << "/tetris.bin";
  }
};

// The acceptance command, shortened: ALE_ROMS_DIR names the folder holding tetris.bin.
TEST_F(AleCli, PongConfigTrainsOnTetrisCheckpointsAndResumes) {
  const fs::path run = Scratch() / "tetris-a3c";
  const std::string roms = "ALE_ROMS_DIR=" + kRoms;
  const Outcome o =
      RunCli("train " + PongConfig() +
                 " --set env.id=ALE/Tetris-v5 --threads 2 --max-steps 600 --seed 3 --quiet --run-dir " + run.string(),
             roms);
  ASSERT_EQ(o.code, 0) << o.err;
  const std::string summary = Slurp(run / "summary.json");
  EXPECT_NE(summary.find("\"stop_reason\": \"max_steps\""), std::string::npos) << summary;
  ASSERT_TRUE(fs::exists(run / "checkpoints" / "latest"));
  EXPECT_NE(Slurp(run / "config.yaml").find("ALE/Tetris-v5"), std::string::npos);

  const Outcome r = RunCli("resume " + run.string() + " --max-steps 1200 --quiet", roms);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string resumed = Slurp(run / "summary.json");
  EXPECT_NE(resumed.find("\"resumed\": true"), std::string::npos) << resumed;
  EXPECT_NE(resumed.find("\"stop_reason\": \"max_steps\""), std::string::npos) << resumed;

  // env.rom_path instead of the folder: recorded absolute, so resume needs no ALE_ROMS_DIR
  const fs::path run2 = Scratch() / "tetris-rom-path";
  const Outcome p = RunCli("train " + PongConfig() + " --set env.id=ALE/Tetris-v5 --set env.rom_path=" + kRoms +
                           "/tetris.bin --threads 1 --max-steps 200 --quiet --run-dir " + run2.string());
  ASSERT_EQ(p.code, 0) << p.err;
  const Outcome p2 = RunCli("resume " + run2.string() + " --max-steps 400 --quiet");
  EXPECT_EQ(p2.code, 0) << p2.err;
}

struct BadRom {
  std::string name;
  std::string contents;  // "<missing>": no file; "<cut>": the first half of tetris.bin
  std::string set;       // extra --set arguments
  std::string expected;  // in the one stderr line
};

class AleBadInput : public ::testing::TestWithParam<BadRom> {};

TEST_P(AleBadInput, OneLineExitCodeTwoNoRunDirectory) {
  if (!fs::exists(kRoms + "/tetris.bin")) GTEST_SKIP() << "no " << kRoms << "/tetris.bin";
  const BadRom& c = GetParam();
  const fs::path rom = Scratch() / (c.name + ".bin");
  if (c.contents == "<cut>") {
    const std::string full = Slurp(kRoms + "/tetris.bin");
    std::ofstream(rom, std::ios::binary) << full.substr(0, full.size() / 2);
  } else if (c.contents != "<missing>") {
    std::ofstream(rom, std::ios::binary) << c.contents;
  }
  const fs::path run = Scratch() / ("run-" + c.name);
  const std::string rom_set = c.contents.empty() ? "" : " --set env.rom_path=" + rom.string();
  const Outcome o = RunCli("train " + PongConfig() + rom_set + " " + c.set + " --quiet --run-dir " + run.string(),
                           "ALE_ROMS_DIR=" + kRoms);
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_NE(o.err.find(c.expected), std::string::npos) << "stderr was: " << o.err;
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1) << o.err;
  EXPECT_FALSE(fs::exists(run)) << run;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, AleBadInput,
    ::testing::Values(BadRom{"missing", "<missing>", "--set env.id=ALE/Tetris-v5", "no such file"},
                      BadRom{"text", "this is a text file, not an Atari cartridge\n", "--set env.id=ALE/Tetris-v5",
                             "not an Atari 2600 ROM image"},
                      BadRom{"cut", "<cut>", "--set env.id=ALE/Tetris-v5",
                             "not an Atari 2600 ROM"},  // 1 KiB: too short
                      BadRom{"tetris_named_junk", std::string(4096, 'x'), "--set env.id=ALE/Tetris-v5",
                             "not an Atari 2600 ROM the ALE supports"},
                      // the shipped config asks for ALE/Pong-v5; the folder has only Tetris
                      BadRom{"unknown_game", "", "", "env.id ALE/Pong-v5: no ROM for it"},
                      BadRom{"misspelt_id", "", "--set env.id=ALE/Tetrs-v5", "env.id ALE/Tetrs-v5: no ROM for it"}),
    [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace asyncrl
