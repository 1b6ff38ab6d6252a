// A write that fails in the middle of a run, as a user meets it: a checkpoint that does
// not fit (injected ENOSPC through ASYNCRL_FAULT, or a real EFBIG under RLIMIT_FSIZE, i.e.
// `ulimit -f`), a log, summary.json, report.md, eval.json, a video, scale.csv. Each ends
// the command with exit code 1 and one line naming the file and the OS error; `latest`
// keeps naming an intact checkpoint; `asyncrl resume` afterwards continues exactly (one
// thread: the same params_sha256 as a run that never failed).
#include <gtest/gtest.h>

#include "cli/cli_test_util.h"
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

using asyncrl::cli_test::Outcome;
using asyncrl::cli_test::Slurp;

fs::path Scratch() {
  static const fs::path dir = asyncrl::cli_test::MakeScratch("asyncrl-diskfault");
  return dir;
}

constexpr rlim_t kNoLimit = RLIM_INFINITY;

// Runs `asyncrl ARGS` with `env` before it (e.g. "ASYNCRL_FAULT=..."), under a file size
// limit with SIGXFSZ ignored (as `ulimit -f` in a shell that traps XFSZ): writes past it
// fail with EFBIG.
Outcome RunCli(const std::string& args, const std::string& env = "", rlim_t file_size = kNoLimit) {
  const fs::path out = Scratch() / "stdout.txt", err = Scratch() / "stderr.txt";
  // a hang (a run that cannot stop after a failed write) is exit code 124, not a test
  // process killed by ctest's TIMEOUT with the run left behind
  const std::string cmd = "timeout -k 5 120 " + (env.empty() ? "" : "env " + env + " ") +
                          std::string(ASYNCRL_CLI_PATH) + " " + args + " >" + out.string() + " 2>" + err.string() +
                          " </dev/null";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    if (file_size != kNoLimit) {
      const rlimit r{file_size, file_size};
      ::setrlimit(RLIMIT_FSIZE, &r);
    }
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  Outcome o;
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  o.out = Slurp(out);
  o.err = Slurp(err);
  return o;
}

// the lines of text (split at '\n' and '\r': a status line redraws with '\r') holding `what`
std::vector<std::string> LinesWith(const std::string& text, const std::string& what) {
  std::vector<std::string> lines;
  std::string line;
  for (const char c : text + "\n") {
    if (c == '\n' || c == '\r') {
      if (line.find(what) != std::string::npos) lines.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  return lines;
}

// the one line saying the file could not be written: exactly one line holds the OS's
// text, and it names the file
void ExpectOneLine(const Outcome& o, const std::string& file, const std::string& reason) {
  const std::vector<std::string> lines = LinesWith(o.err, reason);
  ASSERT_EQ(lines.size(), 1u) << "stderr:\n" << o.err;
  EXPECT_NE(lines[0].find(file), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("cannot write '"), std::string::npos) << lines[0];
}

std::string Latest(const fs::path& run) {
  std::string name = Slurp(run / "checkpoints" / "latest");
  while (!name.empty() && name.back() == '\n') name.pop_back();
  return name;
}

int64_t StepsOf(const std::string& ckpt_name) {  // ckpt-<steps>.bin
  return std::stoll(ckpt_name.substr(5, ckpt_name.size() - 9));
}

// `latest` names an intact checkpoint (`asyncrl inspect` verifies every CRC), the only
// checkpoint file in the folder at or after it, and no temporary is left
void ExpectLatestIntact(const fs::path& run) {
  const std::string latest = Latest(run);
  ASSERT_EQ(latest.rfind("ckpt-", 0), 0u) << "latest: '" << latest << "'";
  const Outcome inspect = RunCli("inspect " + (run / "checkpoints" / latest).string());
  EXPECT_EQ(inspect.code, 0) << inspect.err;
  for (const auto& e : fs::directory_iterator(run / "checkpoints")) {
    const std::string name = e.path().filename().string();
    EXPECT_EQ(name.find(".tmp"), std::string::npos) << "a temporary is left: " << name;
    if (name != "latest") {
      EXPECT_LE(StepsOf(name), StepsOf(latest)) << name << " is newer than latest " << latest;
    }
  }
}

std::string Sha(const fs::path& run) {
  std::smatch m;
  const std::string summary = Slurp(run / "summary.json");
  if (!std::regex_search(summary, m, std::regex("\"params_sha256\": \"([0-9a-f]{64})\""))) return "";
  return m[1];
}

// One thread, a checkpoint every 20000 env steps, 60000 steps: bit-for-bit reproducible,
// and its checkpoints grow with the replay (~0.7 MB at 20k steps, ~1.4 MB at 40k).
std::string OneThreadArgs(const fs::path& run) {
  return "train " + std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_acer.yaml --threads 1 --seed 3 " +
         "--max-steps 60000 --target-return 1e9 --set checkpoint.every_steps=20000 " +
         "--set checkpoint.every_seconds=0 --quiet --run-dir " + run.string();
}
constexpr rlim_t kBetweenFirstAndSecondCheckpoint = 1100 * 1000;

// the params of the run that never failed
const std::string& ReferenceSha() {
  static const std::string sha = [] {
    const fs::path run = Scratch() / "reference";
    const Outcome o = RunCli(OneThreadArgs(run));
    EXPECT_EQ(o.code, 0) << o.err;
    return Sha(run);
  }();
  return sha;
}

TEST(DiskFault, ACheckpointThatDoesNotFitEndsTheRunAndResumeContinuesExactly) {
  ASSERT_EQ(ReferenceSha().size(), 64u);
  const fs::path run = Scratch() / "ckpt-enospc";
  const Outcome train = RunCli(OneThreadArgs(run), "ASYNCRL_FAULT='ckpt-*.bin:ENOSPC:after=1'");
  EXPECT_EQ(train.code, 1) << train.err;
  ExpectOneLine(train, (run / "checkpoints" / "ckpt-").string(), "No space left on device");
  ExpectLatestIntact(run);
  const Outcome resume = RunCli("resume " + run.string() + " --quiet");
  EXPECT_EQ(resume.code, 0) << resume.err;
  EXPECT_EQ(Sha(run), ReferenceSha()) << "the resumed run differs from one that never failed";
}

TEST(DiskFault, UnderAFileSizeLimitTrainAndResumeEndCleanlyAndResumeLaterContinuesExactly) {
  ASSERT_EQ(ReferenceSha().size(), 64u);
  const fs::path run = Scratch() / "ckpt-efbig";
  const Outcome train = RunCli(OneThreadArgs(run), "", kBetweenFirstAndSecondCheckpoint);
  EXPECT_EQ(train.code, 1) << train.err;
  ExpectOneLine(train, (run / "checkpoints" / "ckpt-").string(), "File too large");
  ExpectLatestIntact(run);
  const std::string latest = Latest(run);
  // the same limit for resume: its next checkpoint does not fit either
  const Outcome limited = RunCli("resume " + run.string() + " --quiet", "", kBetweenFirstAndSecondCheckpoint);
  EXPECT_EQ(limited.code, 1) << limited.err;
  ExpectOneLine(limited, (run / "checkpoints" / "ckpt-").string(), "File too large");
  ExpectLatestIntact(run);
  EXPECT_EQ(Latest(run), latest);
  const Outcome resume = RunCli("resume " + run.string() + " --quiet");
  EXPECT_EQ(resume.code, 0) << resume.err;
  EXPECT_EQ(Sha(run), ReferenceSha());
}

// the user's case: sixteen... here two threads, a checkpoint every second
TEST(DiskFault, TimedCheckpointsOfSeveralThreads) {
  const fs::path run = Scratch() / "timed";
  const Outcome train = RunCli("train " + std::string(ASYNCRL_SOURCE_DIR) +
                                   "/configs/cartpole_acer.yaml --threads 2 --max-seconds 8 --target-return 1e9 "
                                   "--set checkpoint.every_seconds=1 --quiet --run-dir " +
                                   run.string(),
                               "ASYNCRL_FAULT='ckpt-*.bin:ENOSPC:after=1'");
  EXPECT_EQ(train.code, 1) << train.err;
  ExpectOneLine(train, (run / "checkpoints" / "ckpt-").string(), "No space left on device");
  ExpectLatestIntact(run);
  const Outcome resume = RunCli("resume " + run.string() + " --quiet");
  EXPECT_EQ(resume.code, 0) << resume.err;
  EXPECT_NE(Slurp(run / "summary.json").find("\"resumed\": true"), std::string::npos);
}

struct FileFault {
  std::string name;
  std::string file;   // the basename the line names
  std::string fault;  // ASYNCRL_FAULT
  std::string extra;  // more arguments to train
  std::string reason;
};

void PrintTo(const FileFault& c, std::ostream* os) { *os << c.fault; }

class RunFileFault : public ::testing::TestWithParam<FileFault> {};

TEST_P(RunFileFault, EndsTheRunWithOneLineAndExitCodeOne) {
  const FileFault& c = GetParam();
  const fs::path run = Scratch() / c.name;
  const Outcome train = RunCli(OneThreadArgs(run) + " " + c.extra, "ASYNCRL_FAULT='" + c.fault + "'");
  EXPECT_EQ(train.code, 1) << train.err;
  ExpectOneLine(train, c.file, c.reason);
  if (fs::exists(run / "checkpoints" / "latest")) ExpectLatestIntact(run);
}

INSTANTIATE_TEST_SUITE_P(
    EveryRunFile, RunFileFault,
    ::testing::Values(FileFault{"metrics", "metrics.csv", "metrics.csv:EIO:after=1", "", "Input/output error"},
                      FileFault{"episodes", "episodes.csv", "episodes.csv:ENOSPC:after=2", "",
                                "No space left on device"},
                      FileFault{"eval", "eval.csv", "eval.csv:EFBIG:after=1",
                                "--set eval.every_steps=10000 --set eval.episodes=2", "File too large"},
                      FileFault{"latest", "latest", "latest:EIO:after=1:op=rename", "", "Input/output error"},
                      FileFault{"summary", "summary.json", "summary.json:ENOSPC", "", "No space left on device"},
                      FileFault{"report", "report.md", "report.md:ENOSPC", "", "No space left on device"},
                      FileFault{"config", "config.yaml", "config.yaml:EACCES", "", "Permission denied"}),
    [](const auto& info) { return info.param.name; });

// a run to evaluate, trained once per test process
const fs::path& TrainedRun() {
  static const fs::path run = [] {
    const fs::path r = Scratch() / "trained";
    const Outcome o =
        RunCli("train " + std::string(ASYNCRL_SOURCE_DIR) +
               "/configs/cartpole_acer.yaml --threads 1 --max-steps 5000 --quiet --run-dir " + r.string());
    EXPECT_EQ(o.code, 0) << o.err;
    return r;
  }();
  return run;
}

TEST(DiskFault, EvalJsonThatCannotBeWrittenIsExitCodeOne) {
  const fs::path& run = TrainedRun();
  fs::remove(run / "eval.json");
  const Outcome o = RunCli("eval " + run.string() + " --episodes 2 --quiet", "ASYNCRL_FAULT='eval.json:ENOSPC'");
  EXPECT_EQ(o.code, 1) << o.err;
  ExpectOneLine(o, (run / "eval.json").string(), "No space left on device");
  EXPECT_FALSE(fs::exists(run / "eval.json"));
}

// curves.png is drawn by plot_run.py, outside the io layer's fault seam: a real EFBIG under
// a file size limit that report.md would fit in but the PNG does not
TEST(DiskFault, CurvesThatCannotBeWrittenAreExitCodeOneAndLeaveNoFile) {
  const fs::path& run = TrainedRun();
  fs::remove(run / "curves.png");
  fs::remove(run / "report.md");
  const Outcome o = RunCli("report " + run.string(), "", 16 * 1024);
  EXPECT_EQ(o.code, 1) << o.err;
  ExpectOneLine(o, (run / "curves.png").string(), "File too large");
  EXPECT_FALSE(fs::exists(run / "curves.png"));
  EXPECT_FALSE(fs::exists(run / "curves.png.tmp.png"));
}

TEST(DiskFault, AVideoThatCannotBeWrittenIsExitCodeOneAndLeavesNoFile) {
  const fs::path& run = TrainedRun();
  const fs::path dir = Scratch() / "video";
  fs::create_directories(dir);
  const Outcome o = RunCli("eval " + run.string() + " --episodes 1 --quiet --video " + (dir / "clip.mp4").string(),
                           "ASYNCRL_FAULT='clip.*:EIO'");
  EXPECT_EQ(o.code, 1) << o.err;
  ExpectOneLine(o, (dir / "clip.").string(), "Input/output error");
  EXPECT_TRUE(fs::is_empty(dir)) << "a video file or its temporary is left";
}

TEST(DiskFault, AScaleFileThatCannotBeWrittenIsExitCodeOne) {
  const fs::path out = Scratch() / "scale";
  const Outcome o = RunCli("scale " + std::string(ASYNCRL_SOURCE_DIR) +
                               "/configs/cartpole_acer.yaml --threads 1 --seconds 1 --out " + out.string(),
                           "ASYNCRL_FAULT='scale.csv:ENOSPC'");
  EXPECT_EQ(o.code, 1) << o.err;
  ExpectOneLine(o, (out / "scale.csv").string(), "No space left on device");
  EXPECT_FALSE(fs::exists(out / "scale.csv"));
}

TEST(DiskFault, ABadFaultSpecIsBadInput) {
  const fs::path run = Scratch() / "badspec";
  const Outcome o = RunCli(OneThreadArgs(run), "ASYNCRL_FAULT='ckpt-*.bin:ENOSPACE'");
  EXPECT_EQ(o.code, 2) << o.err;
  EXPECT_EQ(LinesWith(o.err, "ASYNCRL_FAULT").size(), 1u) << o.err;
  EXPECT_FALSE(fs::exists(run));
}

}  // namespace
