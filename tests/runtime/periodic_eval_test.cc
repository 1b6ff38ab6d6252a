#include "asyncrl/runtime/periodic_eval.h"
#include "runtime/runtime_test_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using test_util::Quiet;

fs::path Scratch() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("asyncrl-periodic-eval-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
  }();
  return dir;
}

std::vector<std::vector<std::string>> ReadRows(const fs::path& csv, std::string* header) {
  std::ifstream in(csv);
  std::string line;
  std::vector<std::vector<std::string>> rows;
  if (std::getline(in, line) && header != nullptr) *header = line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

constexpr int kGlobalSteps = 0, kDue = 2, kEpisodes = 3, kMean = 4, kStd = 5, kMin = 6, kMax = 7, kLength = 8,
              kPolicy = 10, kEpsilon = 11;

io::Config SmallCartPole() {
  io::Config c;
  c.env.id = "CartPole-v1";
  c.model.hidden = {32};
  c.runtime.threads = 1;
  c.runtime.seed = 3;
  c.runtime.stop_on_target = false;
  c.runtime.log_every_s = 0.05;
  c.checkpoint.every_seconds = 0;
  c.eval.every_steps = 1000;
  c.eval.episodes = 3;
  return c;
}

// A step counter and parameters that the test sets by hand.
struct FakeRun {
  std::atomic<int64_t> steps{0};
  std::vector<float> params;
  EvalSource Source() {
    EvalSource s;
    s.global_steps = [this] { return steps.load(); };
    s.read_params = [this](float* dst) { std::copy(params.begin(), params.end(), dst); };
    s.wall_s = [] { return 1.5; };
    return s;
  }
};

bool WaitForRows(const PeriodicEval& e, int64_t rows) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (e.state().rows < rows) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return true;
}

TEST(PeriodicEval, RowsAtTheMultiplesThatThePassedStepCountsReach) {
  const io::Config c = SmallCartPole();
  FakeRun run;
  Evaluator reference(c);
  reference.model().Init(DeriveSeed(1, 1));
  run.params.assign(reference.model().params(), reference.model().params() + reference.model().num_params());
  const fs::path csv = Scratch() / "multiples.csv";
  std::string errors;
  {
    PeriodicEval e(c, csv.string(), run.Source(), false, {}, [&](const std::string& m) { errors += m; });
    e.Start();
    run.steps = 999;  // below the first multiple: nothing
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(e.state().rows, 0);
    run.steps = 1000;
    ASSERT_TRUE(WaitForRows(e, 1));
    run.steps = 2500;
    ASSERT_TRUE(WaitForRows(e, 2));
    run.steps = 5200;  // 3000 and 4000 passed unseen: one row, for 5000
    ASSERT_TRUE(WaitForRows(e, 3));
    run.steps = 5999;
    e.Stop(true);  // 5000 is done: no further row
    EXPECT_EQ(e.state().rows, 3);
    EXPECT_EQ(e.state().last_due, 5000);
  }
  // a resumed evaluator appends; stopping with finish evaluates the multiple passed
  {
    run.steps = 7300;
    PeriodicEval e(c, csv.string(), run.Source(), true, {3, 5000}, [&](const std::string& m) { errors += m; });
    e.Start();
    e.Stop(true);
    EXPECT_EQ(e.state().rows, 4);
    EXPECT_EQ(e.state().last_due, 7000);
  }
  EXPECT_EQ(errors, "");
  std::string header;
  const auto rows = ReadRows(csv, &header);
  EXPECT_EQ(header,
            "global_steps,wall_s,due_steps,episodes,mean_return,std_return,min_return,max_return,mean_length,eval_s,"
            "policy,epsilon");
  ASSERT_EQ(rows.size(), 4u);
  const std::vector<std::string> due = {"1000", "2000", "5000", "7000"}, seen = {"1000", "2500", "5200", "7300"};
  // every row holds the same figures: the same parameters, the same eval seeds, and
  // those of `asyncrl eval` (Evaluator::Run with the same options)
  const EvalResult direct = reference.Run(run.params, PeriodicEval::OptionsFor(c));
  for (size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), PeriodicEval::CsvHeader().size()) << i;
    EXPECT_EQ(rows[i][kDue], due[i]);
    EXPECT_EQ(rows[i][kGlobalSteps], seen[i]);
    EXPECT_EQ(rows[i][kEpisodes], "3");
    EXPECT_EQ(rows[i][kPolicy], "greedy");
    EXPECT_EQ(rows[i][kEpsilon], "0");
    EXPECT_EQ(std::stod(rows[i][kMean]), direct.stats.mean);
    EXPECT_EQ(std::stod(rows[i][kStd]), direct.stats.std);
    EXPECT_EQ(std::stod(rows[i][kMin]), direct.stats.min);
    EXPECT_EQ(std::stod(rows[i][kMax]), direct.stats.max);
    // CartPole pays 1 per step: the mean return is the mean length
    EXPECT_EQ(std::stod(rows[i][kMean]), std::stod(rows[i][kLength]));
  }
}

// A hand-checkable case: all-zero parameters give equal logits, so greedy always pushes
// left (action 0), and from CartPole's near-upright starts the pole falls within a few
// dozen steps; min <= mean <= max and std from the same three returns.
TEST(PeriodicEval, FiguresOfAFixedPolicyAreTheEpisodeStatistics) {
  io::Config c = SmallCartPole();
  FakeRun run;
  Evaluator reference(c);
  run.params.assign(reference.model().num_params(), 0.0f);
  const fs::path csv = Scratch() / "zeros.csv";
  {
    PeriodicEval e(c, csv.string(), run.Source(), false, {}, {});
    run.steps = 1000;
    e.Start();
    e.Stop(true);
  }
  const auto rows = ReadRows(csv, nullptr);
  ASSERT_EQ(rows.size(), 1u);
  EvalOptions o = PeriodicEval::OptionsFor(c);
  const EvalResult r = reference.Run(run.params, o);
  ASSERT_EQ(r.episodes.size(), 3u);
  double mean = 0;
  for (const auto& ep : r.episodes) {
    EXPECT_LT(ep.length, 60);
    EXPECT_FALSE(ep.truncated);
    mean += ep.ret / 3.0;
  }
  EXPECT_NEAR(std::stod(rows[0][kMean]), mean, 1e-9);
  EXPECT_LE(std::stod(rows[0][kMin]), std::stod(rows[0][kMean]));
  EXPECT_GE(std::stod(rows[0][kMax]), std::stod(rows[0][kMean]));
}

TEST(PeriodicEval, DqnFamilyEvaluatesWithTheEvalEpsilon) {
  io::Config c = SmallCartPole();
  c.algo = "async_q";
  EXPECT_EQ(PeriodicEval::OptionsFor(c).epsilon, c.dqn.eval_epsilon);
  EXPECT_EQ(PeriodicEval::OptionsFor(c).mode, EvalMode::kGreedy);
  c.algo = "a3c";
  EXPECT_EQ(PeriodicEval::OptionsFor(c).epsilon, 0.0);
}

// The evaluator reads the global parameters and draws from no worker's RNG: one thread,
// a fixed seed, eval on or off, the same training.
TEST(PeriodicEvalTraining, OneThreadTrainsBitForBitTheSameWithEvalOnOrOff) {
  io::Config c = SmallCartPole();
  c.runtime.max_steps = 30000;
  c.eval.every_steps = 0;
  const std::string off = (Scratch() / "off").string(), on = (Scratch() / "on").string();
  const TrainResult a = Train(c, Quiet(off));
  c.eval.every_steps = 2000;
  c.eval.episodes = 5;
  const TrainResult b = Train(c, Quiet(on));
  EXPECT_EQ(a.params_sha256, b.params_sha256);
  EXPECT_EQ(a.global_steps, b.global_steps);
  EXPECT_EQ(a.episodes, b.episodes);
  EXPECT_FALSE(fs::exists(fs::path(off) / "eval.csv"));
  // rows at increasing multiples of 2000, each seen at a step count within the next 2000,
  // the last one at the final multiple (evaluated with the final parameters at the end)
  const auto rows = ReadRows(fs::path(on) / "eval.csv", nullptr);
  ASSERT_FALSE(rows.empty());
  int64_t last = 0;
  for (const auto& row : rows) {
    const int64_t due = std::stoll(row[kDue]), seen = std::stoll(row[kGlobalSteps]);
    EXPECT_EQ(due % 2000, 0) << due;
    EXPECT_GT(due, last);
    EXPECT_GE(seen, due);
    EXPECT_LT(seen, due + 2000);
    EXPECT_EQ(row[kEpisodes], "5");
    last = due;
  }
  EXPECT_EQ(last, b.global_steps / 2000 * 2000);
}

// A resumed run appends to eval.csv after the checkpoint's rows: rows written after the
// checkpoint (as a killed run leaves them) are cut, no multiple is evaluated twice.
TEST(PeriodicEvalTraining, ResumeCutsEvalCsvBackToTheCheckpointAndAppends) {
  io::Config c = SmallCartPole();
  c.runtime.max_steps = 15000;
  c.eval.every_steps = 5000;
  const std::string dir = (Scratch() / "resumed").string();
  const TrainResult first = Train(c, Quiet(dir));
  ASSERT_EQ(first.stop_reason, "max_steps");
  const fs::path csv = fs::path(dir) / "eval.csv";
  const auto before = ReadRows(csv, nullptr);
  ASSERT_FALSE(before.empty());
  EXPECT_EQ(before.back()[kDue], "15000");
  std::ofstream(csv, std::ios::app) << "99999,1,99999,3,1,0,1,1,1,0,greedy,0\n";
  ResumeOptions r;
  r.run_dir = dir;
  r.max_steps = 30000;
  r.console = TrainOptions::Console::kQuiet;
  r.handle_signals = false;
  const TrainResult second = Resume(r);
  ASSERT_EQ(second.stop_reason, "max_steps");
  const auto after = ReadRows(csv, nullptr);
  ASSERT_GT(after.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i) EXPECT_EQ(after[i], before[i]) << i;
  int64_t last = 0;
  for (const auto& row : after) {
    const int64_t due = std::stoll(row[kDue]);
    EXPECT_GT(due, last);
    EXPECT_NE(row[kGlobalSteps], "99999");
    last = due;
  }
  EXPECT_EQ(last, 30000);
}

// A solved policy: configs/cartpole_a3c.yaml, one thread, seed 5 (solved at 557,855
// steps, see eval_test.cc), trained with eval on but stopped on target before the first
// multiple (no row); then an evaluator over its final checkpoint's parameters reports
// what `asyncrl eval` with the same episodes and seed reports, and near 500.
TEST(PeriodicEvalTraining, SolvedPolicyScoresAsAsyncrlEvalReportsIt) {
  const std::string dir = (Scratch() / "solved").string();
  const io::Config c = io::LoadConfigFile(std::string(ASYNCRL_SOURCE_DIR) + "/configs/cartpole_a3c.yaml",
                                          {"runtime.threads=1", "runtime.seed=5", "runtime.max_seconds=0",
                                           "runtime.max_steps=3000000", "eval.every_steps=3000000"});
  const TrainResult t = Train(c, Quiet(dir));
  ASSERT_TRUE(t.solved) << t.stop_reason;
  EXPECT_EQ(ReadRows(fs::path(dir) / "eval.csv", nullptr).size(), 0u);

  const Policy p = LoadPolicy(dir);
  io::Config ec = p.config;
  ec.eval.every_steps = 100000;
  FakeRun run;
  run.params = p.params;
  run.steps = p.header.global_steps;
  const fs::path csv = Scratch() / "solved-eval.csv";
  {
    PeriodicEval e(ec, csv.string(), run.Source(), false, {}, {});
    e.Start();
    e.Stop(true);
  }
  const auto rows = ReadRows(csv, nullptr);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0][kDue], "500000");
  EvalOptions o;
  o.episodes = ec.eval.episodes;
  o.seed = ec.eval.seed;
  const EvalResult direct = Evaluate(p, o);
  EXPECT_EQ(std::stod(rows[0][kMean]), direct.stats.mean);
  EXPECT_EQ(std::stod(rows[0][kStd]), direct.stats.std);
  EXPECT_EQ(std::stod(rows[0][kMin]), direct.stats.min);
  EXPECT_GE(std::stod(rows[0][kMean]), 475.0) << "min " << rows[0][kMin];
}

// The evaluator beside 16 workers, with checkpoints taken while both run: what the
// ThreadSanitizer build checks (scripts/test.sh runs the *Concurrency* suites there).
TEST(PeriodicEvalConcurrency, SixteenWorkersBesideTheEvaluatorAndCheckpoints) {
  io::Config c = SmallCartPole();
  c.runtime.threads = 16;
  c.runtime.max_steps = 60000;
  c.eval.every_steps = 500;
  c.eval.episodes = 2;
  c.checkpoint.every_seconds = 0.05;
  const std::string dir = (Scratch() / "sixteen").string();
  const TrainResult r = Train(c, Quiet(dir));
  EXPECT_EQ(r.stop_reason, "max_steps");
  EXPECT_EQ(r.nonfinite_updates, 0);
  const auto rows = ReadRows(fs::path(dir) / "eval.csv", nullptr);
  ASSERT_FALSE(rows.empty());
  int64_t last = 0;
  for (const auto& row : rows) {
    const int64_t due = std::stoll(row[kDue]);
    EXPECT_EQ(due % 500, 0) << due;
    EXPECT_GT(due, last);  // each multiple at most once, in order
    EXPECT_GE(std::stoll(row[kGlobalSteps]), due);
    EXPECT_EQ(row[kEpisodes], "2");
    last = due;
  }
  EXPECT_LE(last, r.global_steps);
}

}  // namespace
}  // namespace asyncrl::runtime
