#include "asyncrl/runtime/session.h"

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/summary.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "asyncrl/util/sha256.h"

namespace asyncrl::runtime {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

StatusLine::Mode ConsoleMode(TrainOptions::Console c) {
  switch (c) {
    case TrainOptions::Console::kAuto: return StatusLine::Mode::kAuto;
    case TrainOptions::Console::kLive: return StatusLine::Mode::kLive;
    case TrainOptions::Console::kPlain: return StatusLine::Mode::kPlain;
    case TrainOptions::Console::kQuiet: return StatusLine::Mode::kQuiet;
  }
  return StatusLine::Mode::kAuto;
}

void ReadFloatsInto(std::span<const uint8_t> bytes, float* out, size_t n, const std::string& what) {
  ByteReader r(bytes, what);
  if (bytes.size() != n * 4) r.Fail(Format("has ", bytes.size() / 4, " floats, the model has ", n));
  for (size_t i = 0; i < n; ++i) out[i] = r.ReadF32();
}

// The checkpoint must hold this plan's model and env; checked before any worker is built.
std::string CheckResumable(const RunPlan& plan, const io::Checkpoint* resume, std::string what) {
  if (resume == nullptr) return what;
  const io::CheckpointHeader& h = resume->header;
  if (h.model_signature != plan.model_signature) {
    throw InputError(what + ": its model (" + h.model_signature + ") is not this config's model (" +
                     plan.model_signature + ")");
  }
  if (h.env_id != plan.config.env.id) {
    throw InputError(what + ": its env is " + h.env_id + ", the config's is " + plan.config.env.id);
  }
  return what;
}

}  // namespace

Session::Session(const RunPlan& plan, const TrainOptions& options, const io::Checkpoint* resume,
                 std::string resume_what, std::vector<std::string> notes)
    : plan_(plan),
      config_(plan.config),
      options_(options),
      resume_(resume),
      resume_what_(CheckResumable(plan, resume, std::move(resume_what))),
      notes_(std::move(notes)),
      dir_(options.run_dir),
      world_(TheWorld()),
      workers_(static_cast<size_t>(plan.config.runtime.threads)),
      state_(plan.config, plan.num_params, resume != nullptr ? resume->header.wall_s : 0.0),
      // Each worker thread builds its own worker (env, model, buffers) and then waits at the
      // gate until the session is set up: everything a worker allocates, at build time and
      // after, comes from its own thread's malloc arena, so no two workers' hot data share a
      // cache line. Built on short-lived builder threads instead, the arenas of the exited
      // builders were handed to the worker threads crosswise, and with one arena for all
      // (MALLOC_ARENA_MAX=1) 2 workers ran 15-25% slower on CartPole (docs/BENCHMARKS.md).
      pool_(plan.config.runtime.threads, plan.config.runtime.pin,
            [this](int i) { workers_[static_cast<size_t>(i)] = MakeWorker(plan_, i); }) {
  state_.server.EnableAux(plan_.aux);
  if (resume_ != nullptr) {
    RestoreWorkers();  // every worker decoded before anything on disk is touched
    RestoreState();
  } else {
    workers_[0]->model().Init(DeriveSeed(config_.runtime.seed, kStreamInit));
    // model.init_from: the matched layers of a trained network, before the server (and
    // ACER's average or DQN's target network) starts from these parameters
    InitFromSource(config_, workers_[0]->model(), &notes_);
    // only rank 0 writes the run directory (a follower's parameters come from rank 0)
    if (!follower()) io::CreateRunDir(options_.run_dir);
    state_.server.Initialise(workers_[0]->model().params());
  }
  for (int i = 0; i < config_.runtime.threads; ++i) {
    links_.push_back(std::make_unique<WorkerLink>(state_, i, config_, plan_.pause_within_iteration, plan_.frozen));
  }
  if (follower()) {
    state_.StartClock();
    OpenComm();
    return;
  }
  io::WriteFileAtomic((dir_ / "config.yaml").string(), io::ToYaml(config_));
  OpenEvaluator();
  state_.StartClock();
  // episodes.csv gets a rank column in a run of several ranks (and keeps it once it has one)
  const std::string episodes_csv = (dir_ / "episodes.csv").string();
  const bool rank_column =
      resume_ != nullptr ? &EpisodesHeaderOf(episodes_csv) == &EpisodesHeaderWithRank() : world_.size > 1;
  logger_ = std::make_unique<RunLogger>(config_, options_.run_dir, ConsoleMode(options_.console), resume_ != nullptr,
                                        metrics_rows_, episode_rows_, state_.Elapsed(), state_.server.global_steps(),
                                        state_.server.updates(), rank_column);
  if (options_.on_metrics_row) logger_->SetRowSink(options_.on_metrics_row);
  checkpointer_ =
      std::make_unique<Checkpointer>(plan_, options_.run_dir, state_, workers_, links_, *logger_, evaluator_.get());
  OpenComm();
}

// Ranks > 1: the communication thread; rank 0's logs and checkpoints take in the others'.
void Session::OpenComm() {
  if (world_.size <= 1) return;
  auto save = [this](bool paused, int64_t generation, Sections* out) {
    const int offset = world_.rank * config_.runtime.threads;
    for (int i = 0; i < config_.runtime.threads; ++i) {
      std::vector<uint8_t> bytes;
      if (!paused || !links_[static_cast<size_t>(i)]->TakeSnapshot(generation, &bytes)) {
        ByteWriter w;
        workers_[static_cast<size_t>(i)]->SaveState(w);
        bytes = w.Take();
      }
      out->emplace_back("worker/" + std::to_string(offset + i), std::move(bytes));
    }
  };
  auto stats = [this] {
    IntervalStats sum;
    for (auto& link : links_) sum.Add(link->TakeStats());
    return sum;
  };
  comm_ = std::make_unique<Comm>(config_, state_, world_, save, stats);
  if (!follower()) {
    logger_->SetRemote(world_.size, [this] { return comm_->TakeRemoteStats(); });
    checkpointer_->SetRemote(comm_.get(), world_.size * config_.runtime.threads);
  }
}

void Session::RestoreWorkers() {
  const int saved = resume_->header.threads;
  const int threads = config_.runtime.threads;
  if (world_.size > 1 || resume_->Has("mpi")) {
    // several ranks, now or when saved: the checkpoint's workers by global id (rank *
    // threads + i), re-dealt over this job's ranks and threads; ids beyond the saved ones
    // start fresh, saved ones beyond this job's are dropped
    const int offset = world_.rank * threads;
    for (int i = 0; i < threads; ++i) {
      const int id = offset + i;
      if (id >= saved) break;
      const auto& bytes = resume_->Section("worker/" + std::to_string(id), resume_what_);
      ByteReader r(bytes, resume_what_ + " (worker " + std::to_string(id) + ")");
      workers_[static_cast<size_t>(i)]->RestoreState(r);
      r.ExpectEnd();
    }
    const int total = world_.size * threads;
    if (world_.rank == 0 && total != saved) {
      notes_.push_back(Format("ranks x threads: the checkpoint has ", saved, " workers, this job ", world_.size, " x ",
                              threads, " = ", total, "; workers ",
                              total > saved ? Format(saved, "..", total - 1, " start fresh")
                                            : Format(total, "..", saved - 1, " are dropped"),
                              " (global worker id = rank x threads + i; parameters, RMSProp statistics and "
                              "counters carry over)"));
    }
    return;
  }
  for (int i = 0; i < std::min(saved, threads); ++i) {
    const auto& bytes = resume_->Section("worker/" + std::to_string(i), resume_what_);
    ByteReader r(bytes, resume_what_ + " (worker " + std::to_string(i) + ")");
    workers_[i]->RestoreState(r);
    r.ExpectEnd();
  }
  if (threads > saved) {
    notes_.push_back(Format("threads: the checkpoint has ", saved, " workers; workers ", saved, "..", threads - 1,
                            " start fresh"));
  } else if (threads < saved) {
    notes_.push_back(Format("threads: the checkpoint has ", saved, " workers; workers ", threads, "..", saved - 1,
                            " are dropped"));
  }
}

// The global state of the checkpoint, then the logs cut back to it (appended to later).
void Session::RestoreState() {
  const io::CheckpointHeader& h = resume_->header;
  const size_t n = state_.server.size();
  ReadFloatsInto(resume_->Section("params", resume_what_), state_.server.params(), n, resume_what_ + " (params)");
  ReadFloatsInto(resume_->Section("rmsprop", resume_what_), state_.server.square_avg(), n,
                 resume_what_ + " (rmsprop)");
  if (plan_.aux.enabled()) {
    ReadFloatsInto(resume_->Section(plan_.aux.name, resume_what_), state_.server.aux(), n,
                   resume_what_ + " (" + plan_.aux.name + ")");
  }
  state_.server.SetCounters(h.global_steps, h.updates);
  state_.nonfinite_updates.store(state_.episodes.Restore(resume_->Section("episodes", resume_what_), resume_what_));
  if (follower()) return;  // rank 0 keeps the logs
  const std::string metrics = (dir_ / "metrics.csv").string();
  metrics_rows_ = io::TruncateCsv(metrics, MetricsHeaderOf(metrics), h.metrics_rows);
  const std::string episodes = (dir_ / "episodes.csv").string();
  episode_rows_ = io::TruncateCsv(episodes, EpisodesHeaderOf(episodes), h.episode_rows);
  if (episode_rows_ < h.episode_rows) {
    notes_.push_back(Format("episodes.csv had ", episode_rows_, " of the checkpoint's ", h.episode_rows, " rows"));
  }
}

// Evaluation during training: a thread of its own that only reads the step count, the
// clock and the global parameters (runtime/periodic_eval.h); eval.csv is cut back to the
// checkpoint's rows like the other logs.
void Session::OpenEvaluator() {
  if (config_.eval.every_steps <= 0) return;
  const std::string eval_csv = (dir_ / "eval.csv").string();
  PeriodicEvalState eval_state;
  bool append = false;
  if (resume_ != nullptr) {
    std::error_code ec;
    if (resume_->Has("eval")) {
      eval_state = PeriodicEval::RestoreState(resume_->Section("eval", resume_what_), resume_what_);
    }
    if (fs::exists(eval_csv, ec)) {
      const int64_t kept = io::TruncateCsv(eval_csv, PeriodicEval::CsvHeader(), eval_state.rows);
      if (kept < eval_state.rows) {
        notes_.push_back(Format("eval.csv had ", kept, " of the checkpoint's ", eval_state.rows, " rows"));
      }
      eval_state.rows = kept;
      append = true;
    } else {
      eval_state.rows = 0;
    }
  }
  EvalSource source;
  source.global_steps = [this] { return state_.server.global_steps(); };
  source.read_params = [this](float* dst) { state_.server.Sync(dst); };
  source.wall_s = [this] { return state_.Elapsed(); };
  evaluator_ = std::make_unique<PeriodicEval>(config_, eval_csv, std::move(source), append, eval_state,
                                              [this](const std::string& message) {
                                                state_.control.RecordError(message);
                                                state_.control.RequestStop(StopReason::kError);
                                              });
}

void Session::StartWorkers() {
  signals_ = std::make_unique<SignalGuard>(options_.handle_signals, world_.size > 1);
  // a resumed run may already be past a limit
  state_.CheckStepLimit(state_.server.global_steps());
  if (config_.runtime.stop_on_target && state_.episodes.solved()) state_.control.RequestStop(StopReason::kTarget);
  if (config_.runtime.max_seconds > 0 && state_.Elapsed() >= config_.runtime.max_seconds) {
    state_.control.RequestStop(StopReason::kMaxSeconds);
  }
  cpu_meter_.Restart();
  if (logger_) logger_->StartCpuClock();  // a follower rank has no logger: rank 0 logs the job
  // a follower's first exchange: its parameters and counters become the global ones
  if (comm_) comm_->Start();
  pool_.Start([this](int i) { RunWorkerLoop(state_, *links_[i], *workers_[i], i); },
              [this] {
                state_.control.RequestStop(StopReason::kError);
                state_.control.ReleaseAll();
              });
  if (evaluator_) evaluator_->Start();
  if (follower()) return;
  for (const auto& n : notes_) std::fprintf(stderr, "asyncrl: %s\n", n.c_str());
  checkpointer_->CheckSpaceAtStart();
}

void Session::MainLoop() {
  const auto log_every =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.runtime.log_every_s));
  auto next_log = Clock::now() + log_every;
  while (!state_.control.stopping()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (signals_->received() != 0) state_.control.RequestStop(StopReason::kSignal);
    if (options_.stop_requested && options_.stop_requested()) state_.control.RequestStop(StopReason::kCallback);
    if (config_.runtime.max_seconds > 0 && state_.Elapsed() >= config_.runtime.max_seconds) {
      state_.control.RequestStop(StopReason::kMaxSeconds);
    }
    if (state_.control.stopping()) break;
    if (follower()) continue;  // rank 0 logs and checkpoints for the job
    if (Clock::now() >= next_log) {
      logger_->LogInterval(state_, links_, false);
      next_log += log_every;
    }
    if (checkpointer_->Due()) checkpointer_->Periodic();
  }
}

TrainResult Session::Run() {
  StartWorkers();
  try {
    MainLoop();
    return Finish();
  } catch (const std::exception& e) {
    Abort(e.what());
    throw;
  }
}

TrainResult Session::Finish() {
  pool_.Join();
  ReadCpuWindow();
  if (follower()) {
    // the last exchange carries this rank's workers to rank 0's final checkpoint
    comm_->Finish();
    MarkSessionEnded();
    signals_.reset();
    return Collect();
  }
  // the evaluator evaluates a multiple passed but not yet evaluated, with the final
  // parameters, unless the run was interrupted or failed
  if (evaluator_) {
    const StopReason why = state_.control.reason();
    evaluator_->Stop(why != StopReason::kSignal && why != StopReason::kError && why != StopReason::kNonFinite);
  }
  logger_->LogInterval(state_, links_, true);
  logger_->FinishConsole();
  checkpointer_->Final();
  if (comm_) {
    comm_->Finish();
    MarkSessionEnded();
  }
  signals_.reset();
  TrainResult result = Collect();
  if (comm_) result.distributed = comm_->Figures();
  WriteSummary(options_.run_dir, config_, plan_.model_signature, resume_ != nullptr, result);
  return result;
}

void Session::Abort(const std::string& error) {
  pool_.StopAndJoin();
  ReadCpuWindow();
  if (comm_) comm_->Finish();
  if (follower()) {
    signals_.reset();
    return;
  }
  if (evaluator_) evaluator_->Stop(false);
  logger_->FinishConsole();
  signals_.reset();
  TrainResult result = Collect();
  result.stop_reason = StopName(StopReason::kError);
  result.error = error;
  try {
    WriteSummary(options_.run_dir, config_, plan_.model_signature, resume_ != nullptr, result);
  } catch (const std::exception&) {
    // the disk that refused the run's files may refuse this one too; the caller reports
    // the first failure, which is the one that matters
  }
}

void Session::ReadCpuWindow() {
  if (cpu_read_) return;
  cpu_window_ = cpu_meter_.Read();
  cpu_read_ = true;
}

void Session::CollectCpu(TrainResult& r) const {
  const CpuWindow& w = cpu_window_;
  r.cpu_wall_s = w.wall_s;
  r.process_cpu_s = w.process_cpu_s;
  r.usable_cores = w.usable_cores;
  r.cpu_of_usable = w.CpuOfUsable(r.threads);
  r.other_load = w.other_load;
  r.contended = w.Contended(r.threads);
  r.worker_cpu_s = 0.0;
  r.worker_wall_s = 0.0;
  for (const auto& link : links_) {
    const double cpu = link->thread_cpu_s(), wall = link->thread_wall_s();
    r.worker_cpu_s += cpu;
    r.worker_wall_s += wall;
    if (wall > 0) r.worker_cpu_min = std::isnan(r.worker_cpu_min) ? cpu / wall : std::min(r.worker_cpu_min, cpu / wall);
  }
  const int64_t steps_before = resume_ != nullptr ? resume_->header.global_steps : 0;
  // per CPU second of the worker threads, where the steps are taken: the main thread's
  // logging is a fixed cost that would weigh on a run that got little CPU
  r.steps_per_cpu_s = r.worker_cpu_s > 0 ? static_cast<double>(r.global_steps - steps_before) / r.worker_cpu_s : NAN;
  const IntervalStats& stats = logger_->session_stats();
  const auto cpu_shares = stats.CpuShares();
  r.phase_cpu_shares.assign(cpu_shares.begin(), cpu_shares.end());
  r.corun_steps_per_cpu_s = stats.corun.StepsPerCpuSecond();
  r.solo_steps_per_cpu_s = stats.solo.StepsPerCpuSecond();
  r.corun_iterations = stats.corun.iterations;
  r.corun_share = stats.CorunShare();
}

TrainResult Session::Collect() {
  TrainResult r;
  const EpisodeBook::Snapshot ep = state_.episodes.Take(nullptr);
  r.solved = ep.solved;
  r.solved_at_s = ep.solved_at_s;
  r.solved_at_steps = ep.solved_at_steps;
  r.final_mean_return_100 = ep.mean100;
  r.best_mean_return_100 = ep.best100;
  r.global_steps = state_.server.global_steps();
  r.updates = state_.server.updates();
  r.episodes = ep.episodes;
  r.nonfinite_updates = state_.nonfinite_updates.load();
  r.wall_s = state_.Elapsed();
  const double session_s = r.wall_s - state_.wall_offset();
  const int64_t steps_before = resume_ != nullptr ? resume_->header.global_steps : 0;
  const int64_t updates_before = resume_ != nullptr ? resume_->header.updates : 0;
  r.steps_per_s = session_s > 0 ? static_cast<double>(r.global_steps - steps_before) / session_s : 0.0;
  r.updates_per_s = session_s > 0 ? static_cast<double>(r.updates - updates_before) / session_s : 0.0;
  r.threads = config_.runtime.threads;
  r.stop_reason = StopName(state_.control.reason());
  r.error = state_.control.error();
  if (follower()) return r;  // rank 0 reports the job
  const IntervalStats& stats = logger_->session_stats();
  r.staleness_mean = stats.StalenessMean();
  r.staleness_p95 = stats.StalenessQuantile(0.95);
  const auto shares = stats.Shares();
  r.phase_shares.assign(shares.begin(), shares.end());
  r.stop_reason = StopName(state_.control.reason());
  r.error = state_.control.error();
  r.params_sha256 = Sha256::Hex(state_.server.params(), state_.server.size() * sizeof(float));
  r.notes = notes_;
  const CheckpointTotals& ck = checkpointer_->totals();
  r.last_checkpoint = ck.last;
  r.checkpoints_written = ck.written;
  r.checkpoints_skipped = ck.skipped;
  r.max_pause_ms = ck.max_pause_ms;
  r.max_pause_wait_ms = ck.max_pause_wait_ms;
  r.max_pause_copy_ms = ck.max_pause_copy_ms;
  r.episode_rows = logger_->episode_rows();
  CollectCpu(r);
  rusage usage{};  // ru_maxrss: the process's peak resident set, in KiB on Linux
  if (getrusage(RUSAGE_SELF, &usage) == 0) r.peak_rss_mb = static_cast<double>(usage.ru_maxrss) / 1024.0;
  return r;
}

}  // namespace asyncrl::runtime
