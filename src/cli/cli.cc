#include "asyncrl/cli/cli.h"

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/env/bench.h"
#include "asyncrl/env/check.h"
#include "asyncrl/env/plugin.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/io/checkpoint.h"
#include "asyncrl/io/checkpoint_bench.h"
#include "asyncrl/io/config.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/nn/bench.h"
#include "asyncrl/optim/bench.h"
#include "asyncrl/runtime/distributed.h"
#include "asyncrl/runtime/eval.h"
#include "asyncrl/runtime/report.h"
#include "asyncrl/runtime/scale.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/util/build_info.h"
#include "asyncrl/util/compress.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/error.h"

namespace asyncrl::cli {
namespace {

constexpr int kExitBadInput = 2;

struct TrainArgs {
  std::string config;
  std::optional<int> threads;
  std::optional<uint64_t> seed;
  std::optional<int64_t> max_steps;
  std::optional<double> max_seconds;
  std::optional<double> target_return;
  std::string run_dir;
  std::string init_from;
  std::vector<std::string> sets;
  std::vector<std::string> plugins;
  bool plain = false;
  bool quiet = false;
};

std::string DescribeRunDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::string out = "run directory: " + dir + "\n";
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  const auto describe = [](const std::string& name) -> std::string {
    if (name == "config.yaml") return "the fully resolved config";
    if (name == "metrics.csv") {
      return "one row per log interval: steps, mean return, losses, lr, exact episode statistics";
    }
    if (name == "episodes.csv") return "finished episodes (all, or a sample beyond runtime.episode_log_rate per second)";
    if (name == "summary.json") return "final figures, stop reason, params_sha256";
    if (name == "checkpoints") return "checkpoints";
    if (name == "eval.json") return "the last asyncrl eval: returns, mean, std";
    if (name == "eval.csv") return "one row per evaluation during training (eval.every_steps)";
    if (name == "curves.png") return "learning curves (scripts/plot_run.py)";
    if (name == "report.md") return "the run's figures, curves and config (asyncrl report)";
    return "";
  };
  for (const auto& n : names) {
    char line[256];
    std::snprintf(line, sizeof line, "  %-14s %s\n", n.c_str(), describe(n).c_str());
    out += line;
  }
  return out;
}

int Finish(const runtime::TrainResult& r, const std::string& run_dir, const std::string& resume_dir);

// Plugin paths made absolute against the working directory (an existing file also
// canonical), so that a run's config.yaml names the same files from anywhere.
std::vector<std::string> AbsolutePluginPaths(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const std::string& p : paths) {
    std::error_code ec;
    const std::filesystem::path canonical = std::filesystem::canonical(p, ec);
    out.push_back(ec ? std::filesystem::absolute(p).lexically_normal().string() : canonical.string());
  }
  return out;
}

// env::LoadPlugins, its errors prefixed with where the paths came from
void LoadPluginsFor(const std::string& where, const std::vector<std::string>& paths) {
  try {
    env::LoadPlugins(paths);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

// `asyncrl resume` loads the plugins its run trained with before the run's config is
// checked (runtime::Resume looks env.id up); a run without a readable config.yaml is left
// to Resume to report.
void LoadRunPlugins(const std::string& run_dir) {
  const std::filesystem::path config = std::filesystem::path(run_dir) / "config.yaml";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(config, ec)) return;
  LoadPluginsFor(config.string() + ": env.plugins", io::LoadConfigFile(config.string()).env.plugins);
}

std::string FormatSpace(const env::Space& s) {
  if (s.discrete()) return s.ToString();
  // Box(3) [-1, 1] when every element has the same bounds, else Box(3)
  for (std::size_t i = 1; i < s.low.size(); ++i) {
    if (s.low[i] != s.low[0] || s.high[i] != s.high[0]) return s.ToString();
  }
  if (s.low.empty()) return s.ToString();
  return s.ToString() + " [" + io::FormatDouble(s.low[0]) + ", " + io::FormatDouble(s.high[0]) + "]";
}

// `asyncrl envs`: every registered id, its spaces, limit, threshold and origin
int RunEnvs(const std::vector<std::string>& plugins) {
  LoadPluginsFor("--plugin", AbsolutePluginPaths(plugins));
  std::printf("%-28s %-22s %-22s %6s %9s  %s\n", "id", "observation", "action", "limit", "threshold", "from");
  for (const env::Registration& r : env::Registrations()) {
    std::string obs = "?", act = "?";
    try {
      const std::unique_ptr<env::Env> e = r.make();
      obs = FormatSpace(e->observation_space());
      act = FormatSpace(e->action_space());
    } catch (const std::exception& e) {
      obs = std::string("(factory threw: ") + e.what() + ")";
    }
    const std::string limit = r.spec.max_episode_steps > 0 ? std::to_string(r.spec.max_episode_steps) : "none";
    const std::string threshold = r.spec.has_reward_threshold ? io::FormatDouble(r.spec.reward_threshold) : "none";
    std::printf("%-28s %-22s %-22s %6s %9s  %s\n", r.spec.id.c_str(), obs.c_str(), act.c_str(), limit.c_str(),
                threshold.c_str(), r.origin.c_str());
  }
  return 0;
}

struct CheckEnvArgs {
  std::string id;
  std::vector<std::string> plugins;
  env::CheckOptions options;
};

// `asyncrl check-env`: the conformance checks, one line each; 0 all passed, 1 one failed
int RunCheckEnv(const CheckEnvArgs& args) {
  LoadPluginsFor("--plugin", AbsolutePluginPaths(args.plugins));
  const std::vector<env::CheckResult> results = env::CheckEnv(args.id, args.options);
  int failed = 0;
  for (const env::CheckResult& r : results) {
    std::printf("%s  %-26s %s\n", r.passed ? "pass" : "FAIL", r.name.c_str(), r.what.c_str());
    if (!r.passed) {
      std::printf("      %s\n", r.detail.c_str());
      ++failed;
    }
  }
  std::printf("%s: %zu of %zu checks passed (seed %llu, %d steps)\n", args.id.c_str(), results.size() - failed,
              results.size(), static_cast<unsigned long long>(args.options.seed), args.options.steps);
  return failed == 0 ? 0 : 1;
}

int RunTrain(const TrainArgs& args) {
  std::vector<std::string> overrides = args.sets;
  // the command-line flags override their keys, after any --set
  if (args.threads) overrides.push_back("runtime.threads=" + std::to_string(*args.threads));
  if (args.seed) overrides.push_back("runtime.seed=" + std::to_string(*args.seed));
  if (args.max_steps) overrides.push_back("runtime.max_steps=" + std::to_string(*args.max_steps));
  if (args.max_seconds) overrides.push_back("runtime.max_seconds=" + io::FormatDouble(*args.max_seconds));
  if (args.target_return) {
    overrides.push_back("runtime.target_return=" + io::FormatDouble(*args.target_return));
    overrides.push_back("runtime.stop_on_target=true");
  }
  if (!args.run_dir.empty()) overrides.push_back("runtime.run_dir=" + args.run_dir);
  if (!args.init_from.empty()) overrides.push_back("model.init_from=" + args.init_from);
  io::Config config = io::LoadConfigFile(args.config, overrides);
  // --plugin appends to env.plugins; config.yaml records absolute paths for resume and eval
  for (const std::string& p : args.plugins) config.env.plugins.push_back(p);
  config.env.plugins = AbsolutePluginPaths(config.env.plugins);
  LoadPluginsFor("env.plugins", config.env.plugins);
  // config.yaml records the ROM's absolute path, for resume and eval from elsewhere
  if (!config.env.rom_path.empty()) config.env.rom_path = AbsolutePluginPaths({config.env.rom_path})[0];

  runtime::TrainOptions options;
  options.config_path = args.config;
  options.run_dir = config.runtime.run_dir.empty() ? io::DefaultRunDir(args.config) : config.runtime.run_dir;
  if (args.quiet) options.console = runtime::TrainOptions::Console::kQuiet;
  else if (args.plain) options.console = runtime::TrainOptions::Console::kPlain;

  runtime::CheckRunnable(config);
  runtime::CheckTransfer(config);     // a bad source leaves no run directory either
  const runtime::World& world = runtime::TheWorld();
  if (world.size > 1) {
    // several MPI ranks: rank 0's run directory (the default name has a timestamp), which
    // only rank 0 writes
    options.run_dir = runtime::BroadcastFromRoot(options.run_dir);
    config.runtime.run_dir = runtime::BroadcastFromRoot(config.runtime.run_dir);
    runtime::CheckSameJob(runtime::Resolve(config));  // before rank 0 creates anything
    if (world.rank != 0) return runtime::ExitCode(runtime::Train(config, options));
  }
  io::CreateRunDir(options.run_dir);  // before the banner: an unwritable folder is then the only line
  if (world.size > 1) {
    std::fprintf(stderr, "asyncrl train: %d MPI ranks x %d threads\n", world.size, config.runtime.threads);
  }
  std::fprintf(stderr, "asyncrl train: %s on %s, %d %s, seed %llu -> %s\n", config.algo.c_str(),
               config.env.id.c_str(), config.runtime.threads, config.runtime.threads == 1 ? "thread" : "threads",
               static_cast<unsigned long long>(config.runtime.seed),
               options.run_dir.c_str());
  return Finish(runtime::Train(config, options), options.run_dir, options.run_dir);
}

// What a finished (or stopped) session prints; returns its exit code.
int Finish(const runtime::TrainResult& r, const std::string& run_dir, const std::string& resume_dir) {
  const io::Config resolved = io::LoadConfigFile((std::filesystem::path(run_dir) / "config.yaml").string());
  std::printf("stopped: %s after %.1f s, %lld env steps (%.0f steps/s), %lld episodes\n", r.stop_reason.c_str(),
              r.wall_s, static_cast<long long>(r.global_steps), r.steps_per_s, static_cast<long long>(r.episodes));
  if (r.solved) {
    std::printf("solved: mean return of 100 episodes reached %g at %.1f s, %lld env steps\n",
                resolved.runtime.target_return, r.solved_at_s, static_cast<long long>(r.solved_at_steps));
  } else if (std::isfinite(resolved.runtime.target_return)) {
    std::printf("not solved: best mean100 %.1f, target %g\n", r.best_mean_return_100, resolved.runtime.target_return);
  }
  if (!r.error.empty()) std::fprintf(stderr, "asyncrl: %s\n", r.error.c_str());
  if (!r.last_checkpoint.empty()) std::printf("checkpoint: %s\n", r.last_checkpoint.c_str());
  // the learning curves and report.md (asyncrl report), to look at the run; failing to
  // draw them does not fail the run
  int report_failed = 0;
  try {
    const runtime::ReportResult report = runtime::WriteReport(run_dir);
    if (!report.plotted) std::fprintf(stderr, "asyncrl: %s\n", report.plot_error.c_str());
  } catch (const IoError& e) {
    // the disk refused report.md: the run itself is complete, but a full disk is news
    std::fprintf(stderr, "asyncrl: %s\n", e.what());
    report_failed = 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asyncrl: curves.png and report.md were not written: %s\n", e.what());
  }
  std::printf("%s", DescribeRunDir(run_dir).c_str());
  if (r.stop_reason == "signal" || r.stop_reason == "nonfinite" || r.stop_reason == "error") {
    std::printf("to continue: asyncrl resume %s\n", resume_dir.c_str());
  }
  const int code = runtime::ExitCode(r);
  return code != 0 ? code : report_failed;
}

// `asyncrl inspect`: a checkpoint's header and sections; exit 2 when it is damaged.
int RunInspect(const std::string& target) {
  std::string path = target;
  io::Checkpoint c;
  if (std::filesystem::is_directory(target)) {
    const std::filesystem::path dir = std::filesystem::path(target) / "checkpoints";
    std::vector<std::string> skipped;
    c = io::LoadNewestCheckpoint(std::filesystem::is_directory(dir) ? dir.string() : target, &path, &skipped);
    for (const auto& s : skipped) std::fprintf(stderr, "asyncrl inspect: skipping damaged %s\n", s.c_str());
  } else {
    c = io::ReadCheckpointFile(target);
  }
  const auto& h = c.header;
  std::printf("file: %s\nformat: %u\nalgo: %s\nenv_id: %s\nmodel: %s\nnum_params: %llu\n", path.c_str(), c.format,
              h.algo.c_str(), h.env_id.c_str(), h.model_signature.c_str(), static_cast<unsigned long long>(h.num_params));
  std::printf("global_steps: %lld\nupdates: %lld\nepisodes: %lld\nwall_s: %s\nthreads: %d\n",
              static_cast<long long>(h.global_steps), static_cast<long long>(h.updates),
              static_cast<long long>(h.episodes), io::FormatDouble(h.wall_s).c_str(), h.threads);
  // the build and machine that wrote it (format 1 files do not record them)
  const Provenance& p = h.provenance;
  const auto known = [](const std::string& s) { return s.empty() ? std::string("unknown") : s; };
  std::printf("version: %s\ngit_commit: %s\ngit_dirty: %s\ncompiler: %s\ncompiler_flags: %s\ncpu_model: %s\n",
              known(p.version).c_str(), known(p.git_commit).c_str(),
              p.version.empty() ? "unknown" : (p.git_dirty ? "true" : "false"), known(p.compiler).c_str(),
              known(p.compiler_flags).c_str(), known(p.cpu_model).c_str());
  if (p.nproc > 0) {
    std::printf("nproc: %d\n", p.nproc);
  } else {
    std::printf("nproc: unknown\n");
  }
  const std::string change = DescribeProvenanceChange(p, ThisBuild());
  if (!change.empty()) std::printf("note: %s\n", change.c_str());
  uint64_t raw = 0, stored = 0;
  for (size_t i = 0; i < c.sections.size(); ++i) {
    raw += c.sections[i].second.size();
    stored += i < c.storage.size() ? c.storage[i].stored_bytes : c.sections[i].second.size();
  }
  std::printf("sections: %zu (%llu bytes, %llu on disk, every CRC-32 verified)\n", c.sections.size(),
              static_cast<unsigned long long>(raw), static_cast<unsigned long long>(stored));
  for (size_t i = 0; i < c.sections.size(); ++i) {
    const io::SectionStorage s = i < c.storage.size() ? c.storage[i] : io::SectionStorage{};
    std::printf("  %-12s %12zu bytes  %s %llu\n", c.sections[i].first.c_str(), c.sections[i].second.size(),
                CodecName(s.codec), static_cast<unsigned long long>(s.stored_bytes));
  }
  return 0;
}

struct EvalArgs {
  std::string target;
  runtime::EvalOptions options;
  bool sample = false, greedy = false, random = false;
  std::string json;
  bool quiet = false;
};

// `asyncrl eval`: per-episode lines, the statistics, eval.json (run directories).
int RunEval(EvalArgs args) {
  runtime::EvalOptions& o = args.options;
  if (static_cast<int>(args.sample) + static_cast<int>(args.greedy) + static_cast<int>(args.random) > 1) {
    throw InputError("--greedy, --sample and --random exclude each other");
  }
  if (args.sample) o.mode = runtime::EvalMode::kSample;
  if (args.random) o.mode = runtime::EvalMode::kRandom;
  runtime::ValidateEvalOptions(o);
  const runtime::Policy policy = runtime::LoadPolicy(args.target);
  for (const auto& s : policy.skipped) std::fprintf(stderr, "asyncrl eval: skipping damaged %s\n", s.c_str());
  std::string json = args.json;
  if (json.empty() && !policy.run_dir.empty()) json = (std::filesystem::path(policy.run_dir) / "eval.json").string();
  if (!json.empty()) {
    // before any episode (or video): eval.json will be writable
    const std::filesystem::path p(json);
    const int e = io::ProbeWritableDir((p.has_parent_path() ? p.parent_path() : std::filesystem::path(".")).string());
    if (e != 0) throw InputError("cannot write '" + json + "': " + std::strerror(e));
  }
  std::printf("checkpoint: %s (%s on %s, %lld env steps, %.1f s of training)\n", policy.checkpoint_path.c_str(),
              policy.header.algo.c_str(), policy.config.env.id.c_str(),
              static_cast<long long>(policy.header.global_steps), policy.header.wall_s);
  std::fflush(stdout);
  const auto on_episode = [&](int i, const runtime::EpisodeOutcome& e) {
    if (args.quiet) return;
    std::printf("episode %3d  return %10.2f  length %6lld%s\n", i + 1, e.ret, static_cast<long long>(e.length),
                e.truncated ? "  (time limit)" : "");
  };
  const runtime::EvalResult r = runtime::Evaluate(policy, o, on_episode);
  std::printf("policy: %s; eval seed %llu\n", r.policy.c_str(), static_cast<unsigned long long>(o.seed));
  std::printf("return: mean %.2f +- %.2f (std) over %zu episodes, min %.2f, max %.2f; mean length %.1f\n",
              r.stats.mean, r.stats.std, r.episodes.size(), r.stats.min, r.stats.max, r.stats.mean_length);
  if (!r.video_path.empty()) {
    std::printf("video: %s (%s, %dx%d, %g fps, %lld frames, first %d episode%s)\n", r.video_path.c_str(),
                r.video_codec.c_str(), r.video_width, r.video_height, r.video_fps,
                static_cast<long long>(r.video_frames), std::min(o.video_episodes, o.episodes),
                std::min(o.video_episodes, o.episodes) == 1 ? "" : "s");
    if (r.video_path != o.video_path) {
      std::fprintf(stderr, "asyncrl eval: no codec for %s opened; wrote Motion JPEG to %s instead\n",
                   o.video_path.c_str(), r.video_path.c_str());
    }
  }
  if (!json.empty()) {
    io::WriteFileAtomic(json, runtime::EvalJson(policy, o, r));  // IoError: exit 1
    std::printf("eval.json: %s\n", json.c_str());
  }
  return 0;
}

}  // namespace

int Main(int argc, char** argv) {
  CLI::App app{"asyncrl: asynchronous deep reinforcement learning on CPUs (A3C, ACER, DQN)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("asyncrl ") + ASYNCRL_VERSION);

  TrainArgs train;
  auto* train_cmd = app.add_subcommand("train", "train a config; writes a run directory");
  train_cmd->add_option("config", train.config, "config file (YAML)")->required();
  train_cmd->add_option("--threads", train.threads, "worker threads (runtime.threads)");
  train_cmd->add_option("--seed", train.seed, "master seed (runtime.seed)");
  train_cmd->add_option("--max-steps", train.max_steps, "stop after this many env steps (runtime.max_steps)");
  train_cmd->add_option("--max-seconds", train.max_seconds, "stop after this many seconds (runtime.max_seconds)");
  train_cmd->add_option("--target-return", train.target_return,
                        "stop when the mean of the last 100 episodes reaches it (runtime.target_return, "
                        "runtime.stop_on_target=true)");
  train_cmd->add_option("--run-dir", train.run_dir, "run directory (default runs/<config>-<time>)");
  train_cmd->add_option("--init-from", train.init_from,
                        "start the network from a trained run's newest checkpoint or a checkpoint file, layers "
                        "matched by name and shape (model.init_from; model.init_layers, model.freeze)");
  train_cmd->add_option("--set", train.sets, "override any key: --set a3c.t_max=20 (repeatable)");
  train_cmd->add_option("--plugin", train.plugins,
                        "load an env plugin (a shared library, docs/ENVS.md) before the env is looked up; "
                        "appended to env.plugins (repeatable)");
  train_cmd->add_flag("--plain", train.plain, "plain progress lines instead of the live status line");
  train_cmd->add_flag("--quiet", train.quiet, "no progress output");

  runtime::ResumeOptions resume;
  bool resume_plain = false, resume_quiet = false;
  auto* resume_cmd = app.add_subcommand("resume", "continue a stopped or crashed run from its newest valid checkpoint");
  resume_cmd->add_option("run_dir", resume.run_dir, "run directory")->required();
  resume_cmd->add_option("--max-steps", resume.max_steps, "new total env-step limit (runtime.max_steps)");
  resume_cmd->add_option("--max-seconds", resume.max_seconds, "new total wall-second limit (runtime.max_seconds)");
  resume_cmd->add_option("--target-return", resume.target_return,
                         "stop when the mean of the last 100 episodes reaches it (runtime.target_return)");
  resume_cmd->add_option("--threads", resume.threads, "worker threads; extra ones start fresh");
  resume_cmd->add_flag("--plain", resume_plain, "plain progress lines instead of the live status line");
  resume_cmd->add_flag("--quiet", resume_quiet, "no progress output");
  EvalArgs eval;
  auto* eval_cmd = app.add_subcommand(
      "eval",
      "play episodes with a trained policy (a run's newest checkpoint, or a checkpoint file) on fresh seeds: "
      "returns, mean +- std, min, max, eval.json; --video records them");
  eval_cmd->add_option("target", eval.target, "run directory or checkpoint file")->required();
  eval_cmd->add_option("--episodes", eval.options.episodes, "episodes to play")->capture_default_str();
  eval_cmd->add_option("--seed", eval.options.seed,
                       "eval seed: episode i starts from a seed derived from it, apart from every training seed")
      ->capture_default_str();
  eval_cmd->add_flag("--greedy", eval.greedy,
                     "the default: argmax of pi (discrete), the mean of pi clipped to the action box (Gaussian)");
  eval_cmd->add_flag("--sample", eval.sample, "sample actions from pi, as the training workers do");
  eval_cmd->add_flag("--random", eval.random, "uniformly random actions: the baseline on the same seeds");
  eval_cmd->add_option("--epsilon", eval.options.epsilon,
                       "a random action with this probability (the DQN convention: --epsilon 0.05 --noop-max 30)");
  eval_cmd->add_option("--noop-max", eval.options.noop_max,
                       "U{1..N} no-op steps after each reset where the env has a no-op (default: pixel envs "
                       "env.noop_max, others none)");
  eval_cmd->add_option("--video", eval.options.video_path,
                       "record the first episode(s) to FILE (.mp4: H.264, else MPEG-4; .avi: Motion JPEG; .mkv, .webm)");
  eval_cmd->add_option("--video-episodes", eval.options.video_episodes, "episodes to record")->capture_default_str();
  eval_cmd->add_option("--fps", eval.options.fps, "video frames per second (default: the env's real-time rate)");
  eval_cmd->add_option("--codec", eval.options.codec, "video codec FOURCC (avc1, mp4v, MJPG, VP90); no fallback");
  eval_cmd->add_option("--json", eval.json, "write eval.json here (default: into the run directory, if one was given)");
  eval_cmd->add_flag("--quiet", eval.quiet, "no per-episode lines");

  std::string report_dir;
  runtime::ReportOptions report;
  auto* report_cmd = app.add_subcommand(
      "report", "draw a run's learning curves into RUN_DIR/curves.png (scripts/plot_run.py, matplotlib) and write "
      "RUN_DIR/report.md");
  report_cmd->add_option("run_dir", report_dir, "run directory")->required();
  report_cmd->add_option("--compare", report.compare, "overlay another run directory's curves (repeatable)")
      ->allow_extra_args(false);
  report_cmd->add_option("--out", report.curves_path, "write the curves here instead of RUN_DIR/curves.png");
  runtime::ScaleOptions scale;
  std::string scale_threads = "1,2,4,8,16";
  auto* scale_cmd = app.add_subcommand(
      "scale", "thread-count scaling study: one fresh run per thread count (and seed); writes scale.csv, scale.md, "
               "scale.png");
  scale_cmd->add_option("config", scale.config_path, "config file (YAML)")->required();
  scale_cmd->add_option("--threads", scale_threads, "thread counts, comma-separated (default 1,2,4,8,16)");
  scale_cmd->add_option("--seconds", scale.seconds, "seconds per run (default 20; the cap with --target-return)");
  scale_cmd->add_option("--seeds", scale.seeds, "seeds per thread count (default 1)");
  scale_cmd->add_option("--target-return", scale.target_return,
                        "also measure wall time and env steps to this mean100 (runs stop there)");
  scale_cmd->add_flag("--pin", scale.pin, "pin worker i to core i mod ncores");
  scale_cmd->add_flag("--per-core-baseline", scale.per_core_baseline,
                      "1 thread: one run pinned to each core, their mean is the baseline (for machines whose cores "
                      "differ in speed; the thread list must start with 1)");
  scale_cmd->add_option("--out", scale.out_dir, "output folder (default out/scale/<config>-<time>; must be new or empty)");
  scale_cmd->add_option("--set", scale.overrides, "override any config key for every run (repeatable)");
  // issue 25: repeats, the host's ceiling, a quiet machine
  scale_cmd->add_option("--repeats", scale.repeats, "rounds of all thread counts, interleaved; medians (default 1)");
  scale_cmd->add_flag("--ceiling", scale.ceiling,
                      "each round also runs one independent 1-thread process per usable core at once");
  scale_cmd->add_flag("--quiet-machine", scale.quiet_machine,
                      "wait for other processes to use <= 10% of the cores before each run; rerun disturbed runs");
  scale_cmd->add_option("--quiet-wait", scale.quiet_wait_s,
                        "--quiet-machine: longest wait per run, seconds (default 60)");
  scale_cmd->add_option("--retries", scale.retries, "--quiet-machine: reruns of a disturbed run at most (default 2)");
  // issue 21: a study over MPI ranks
  std::string scale_ranks, scale_mpi_args;
  scale_cmd->add_option("--ranks", scale_ranks,
                        "MPI rank counts, comma-separated (e.g. 1,2,4): a study over ranks, each run `mpirun -np R "
                        "asyncrl train` with --threads (one count) worker threads per rank");
  scale_cmd->add_flag("--split-threads", scale.split_threads,
                      "--ranks: deal the --threads workers over the ranks (R ranks x threads/R) instead of per rank");
  scale_cmd->add_option("--mpirun", scale.mpirun, "--ranks: the MPI launcher (default mpirun)");
  scale_cmd->add_option("--mpi-args", scale_mpi_args,
                        "--ranks: arguments for the launcher, one string, e.g. \"--mca btl tcp,self --mca "
                        "btl_tcp_if_include lo\"");

  std::vector<std::string> envs_plugins;
  auto* envs_cmd = app.add_subcommand("envs", "list the registered envs: spaces, step limit, reward threshold, origin");
  envs_cmd->add_option("--plugin", envs_plugins, "load an env plugin first (repeatable)");

  CheckEnvArgs check;
  auto* check_cmd = app.add_subcommand(
      "check-env", "run the conformance checks on a registered env (determinism, bounds, done flags, time limit, "
                   "save/restore, render); exit 1 when one fails");
  check_cmd->add_option("id", check.id, "env id, e.g. CartPole-v1 or mylab/Gridworld-v0")->required();
  check_cmd->add_option("--plugin", check.plugins, "load an env plugin first (repeatable)");
  check_cmd->add_option("--steps", check.options.steps, "random-play steps of the longer checks (>= 100)")
      ->capture_default_str();
  check_cmd->add_option("--seed", check.options.seed, "seed of the envs and the random actions")->capture_default_str();

  std::string inspect_target;
  auto* inspect_cmd = app.add_subcommand("inspect", "verify a checkpoint (or a run's newest) and print its header");
  inspect_cmd->add_option("target", inspect_target, "checkpoint file or run directory")->required();

  std::string config_prefix;
  auto* config_cmd =
      app.add_subcommand("config", "list every config key with its default, type, allowed values and description");
  config_cmd->add_option("prefix", config_prefix, "only the keys that start with it, e.g. dqn or optim.lr");

  std::string bench_what = "all";
  double bench_seconds = 0.5;
  auto* bench_cmd =
      app.add_subcommand("bench", "micro-benchmarks: nn (layers vs SGEMM), apply (shared RMSProp), env (steps/s)");
  std::string bench_checkpoint, bench_out;
  bench_cmd->add_option("what", bench_what, "nn | apply | env | all | checkpoint")
      ->check(CLI::IsMember({"nn", "apply", "env", "all", "checkpoint"}));
  bench_cmd->add_option("--seconds", bench_seconds, "minimum seconds per case");
  bench_cmd->add_option("--checkpoint", bench_checkpoint,
                        "checkpoint: the checkpoint file whose sections are rewritten with each codec");
  bench_cmd->add_option("--out", bench_out, "checkpoint: folder for the rewritten files (default: beside it)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }

  try {
    io::fault::LoadFromEnvironment();  // a bad ASYNCRL_FAULT is rejected before anything runs
    if (*train_cmd) return RunTrain(train);
    if (*resume_cmd) {
      if (resume_quiet) resume.console = runtime::TrainOptions::Console::kQuiet;
      else if (resume_plain) resume.console = runtime::TrainOptions::Console::kPlain;
      if (runtime::TheWorld().size > 1 && runtime::TheWorld().rank != 0) {
        return runtime::ExitCode(runtime::Resume(resume));  // rank 0 reports the job
      }
      LoadRunPlugins(resume.run_dir);
      std::fprintf(stderr, "asyncrl resume: %s\n", resume.run_dir.c_str());
      return Finish(runtime::Resume(resume), resume.run_dir, resume.run_dir);
    }
    if (*inspect_cmd) return RunInspect(inspect_target);
    if (*config_cmd) {
      std::fputs(io::ConfigReferenceText(config_prefix).c_str(), stdout);
      return 0;
    }
    if (*envs_cmd) return RunEnvs(envs_plugins);
    if (*check_cmd) return RunCheckEnv(check);
    if (*eval_cmd) return RunEval(eval);
    if (*report_cmd) {
      const runtime::ReportResult r = runtime::WriteReport(report_dir, report);
      if (r.plotted) {
        std::printf("curves: %s (%lld episodes)\n", r.curves_path.c_str(), static_cast<long long>(r.episodes));
      } else {
        std::fprintf(stderr, "asyncrl report: %s\n", r.plot_error.c_str());
      }
      if (!r.report_path.empty()) std::printf("report: %s\n", r.report_path.c_str());
      return r.plotted ? 0 : 1;
    }
    if (*scale_cmd) {
      scale.threads = runtime::ParseThreadList(scale_threads);
      if (!scale_ranks.empty()) {
        scale.ranks = runtime::ParseThreadList(scale_ranks, "--ranks");
        // without --threads: the config's own threads per rank
        if (scale_cmd->count("--threads") == 0) {
          scale.threads = {io::LoadConfigFile(scale.config_path, scale.overrides).runtime.threads};
        }
      } else if (!scale_mpi_args.empty() || scale_cmd->count("--mpirun") > 0) {
        throw InputError("--mpirun and --mpi-args need --ranks");
      }
      std::istringstream mpi_args(scale_mpi_args);
      for (std::string a; mpi_args >> a;) scale.mpirun_args.push_back(a);
      // a config on a plugin's env: its plugins, before the runs look the id up
      LoadPluginsFor("env.plugins",
                     AbsolutePluginPaths(io::LoadConfigFile(scale.config_path, scale.overrides).env.plugins));
      const runtime::ScaleResult r = runtime::RunScale(scale, std::cerr);
      std::printf("wrote %s/scale.csv, %s/scale.md%s\n", r.out_dir.c_str(), r.out_dir.c_str(),
                  r.plotted ? (", " + r.out_dir + "/scale.png").c_str() : "");
      if (!r.plotted) {
        std::fprintf(stderr, "asyncrl scale: %s\n", r.plot_error.c_str());
        return 1;
      }
      if (!r.runs.empty() && r.runs.back().result.stop_reason == "signal") return 130;
      return 0;
    }
    if (*bench_cmd) {
      if (bench_what == "apply" || bench_what == "all") optim::RunApplyBenchmark(std::cout, bench_seconds);
      if (bench_what == "env" || bench_what == "all") env::RunEnvBenchmark(std::cout, bench_seconds);
      if (bench_what == "nn" || bench_what == "all") nn::RunNnBenchmark(std::cout, bench_seconds);
      if (bench_what == "checkpoint") {
        if (bench_checkpoint.empty()) throw InputError("bench checkpoint: --checkpoint FILE is required");
        io::RunCheckpointCompressionBenchmark(std::cout, bench_checkpoint, bench_out);
      }
      return 0;
    }
  } catch (const InputError& e) {
    std::fprintf(stderr, "asyncrl: %s\n", e.what());
    return kExitBadInput;
  } catch (const IoError& e) {
    // a file of the run could not be written: the run stopped cleanly, its newest complete
    // checkpoint is intact, `asyncrl resume` continues once the cause is fixed
    std::fprintf(stderr, "asyncrl: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "asyncrl: error: %s\n", e.what());
    return 1;
  }
  return 1;
}

}  // namespace asyncrl::cli
