#include "asyncrl/runtime/summary.h"

#include <cmath>
#include <filesystem>

#include "asyncrl/algo/phase.h"
#include "asyncrl/io/run_dir.h"
#include "asyncrl/runtime/transfer.h"
#include "asyncrl/util/build_info.h"

namespace asyncrl::runtime {

std::string SummaryJson(const io::Config& config, const std::string& model_signature, bool resumed,
                        const TrainResult& result) {
  io::JsonObject summary;
  summary.Add("solved", result.solved)
      .Add("solved_at_s", result.solved ? result.solved_at_s : NAN)
      .Add("solved_at_steps", result.solved ? result.solved_at_steps : int64_t{-1})
      .Add("final_mean_return_100", result.final_mean_return_100)
      .Add("best_mean_return_100", result.best_mean_return_100)
      .Add("target_return", config.runtime.target_return)
      .Add("global_steps", result.global_steps)
      .Add("updates", result.updates)
      .Add("episodes", result.episodes)
      .Add("nonfinite_updates", result.nonfinite_updates)
      .Add("wall_s", result.wall_s)
      .Add("steps_per_s", result.steps_per_s)
      .Add("threads", result.threads)
      .Add("algo", config.algo)
      .Add("env_id", config.env.id)
      .Add("seed", config.runtime.seed)
      .Add("model", model_signature)
      .Add("resumed", resumed)
      .Add("checkpoints_written", result.checkpoints_written)
      .Add("checkpoints_skipped", result.checkpoints_skipped)
      .Add("episode_log", config.runtime.episode_log)
      .Add("episode_rows", result.episode_rows)
      .Add("updates_per_s", result.updates_per_s)
      .Add("staleness_mean", result.staleness_mean)
      .Add("staleness_p95", result.staleness_p95)
      .Add("peak_rss_mib", result.peak_rss_mb);
  for (int p = 0; p < algo::kNumPhases; ++p) {
    summary.Add(std::string("share_") + algo::PhaseName(static_cast<algo::Phase>(p)),
                p < static_cast<int>(result.phase_shares.size()) ? result.phase_shares[p] : NAN);
  }
  // CPU-time accounting (issue 25; util/cpu_time.h, docs/SCALING.md "Reading the CPU columns")
  summary.Add("cpu_wall_s", result.cpu_wall_s)
      .Add("process_cpu_s", result.process_cpu_s)
      .Add("usable_cores", result.usable_cores)
      .Add("cpu_of_usable", result.cpu_of_usable)
      .Add("other_load", result.other_load)
      .Add("worker_cpu_s", result.worker_cpu_s)
      .Add("worker_wall_s", result.worker_wall_s)
      .Add("worker_cpu_min", result.worker_cpu_min)
      .Add("steps_per_cpu_s", result.steps_per_cpu_s)
      .Add("corun_steps_per_cpu_s", result.corun_steps_per_cpu_s)
      .Add("solo_steps_per_cpu_s", result.solo_steps_per_cpu_s)
      .Add("corun_iterations", result.corun_iterations)
      .Add("corun_share", result.corun_share)
      .Add("contended", result.contended);
  for (int p = 0; p < algo::kNumPhases; ++p) {
    summary.Add(std::string("cpu_share_") + algo::PhaseName(static_cast<algo::Phase>(p)),
                p < static_cast<int>(result.phase_cpu_shares.size()) ? result.phase_cpu_shares[p] : NAN);
  }
  summary.Add("max_checkpoint_pause_ms", result.max_pause_ms)
      .Add("max_checkpoint_wait_ms", result.max_pause_wait_ms)
      .Add("max_checkpoint_copy_ms", result.max_pause_copy_ms)
      .Add("last_checkpoint", result.last_checkpoint)
      .Add("stop_reason", result.stop_reason)
      .Add("params_sha256", result.params_sha256);
  AddTransferSummary(summary, config);
  if (const DistributedFigures& d = result.distributed; d.ranks > 1) {
    // several MPI ranks (docs/DISTRIBUTED.md): `threads` above is per rank
    summary.Add("ranks", d.ranks)
        .Add("threads_per_rank", d.threads_per_rank)
        .Add("total_workers", d.ranks * d.threads_per_rank)
        .Add("rank_steps_per_s", d.rank_steps_per_s)
        .Add("rank_bytes_per_s", d.rank_bytes_per_s)
        .Add("rank_comm_cpu_share", d.rank_comm_cpu_share)
        .Add("rank_exchange_ms", d.rank_exchange_ms)
        .Add("cross_rank_staleness_mean", d.cross_rank_staleness_mean)
        .Add("cross_rank_staleness_p95", d.cross_rank_staleness_p95)
        .Add("cross_rank_staleness_max", d.cross_rank_staleness_max)
        .Add("exchanges", d.exchanges)
        .Add("bytes_exchanged", d.bytes_exchanged)
        .Add("exchange_every_ms", d.exchange_every_ms)
        // workers never call MPI: their time on communication is zero by construction; the
        // cost is the communication thread's CPU (rank_comm_cpu_share) and the checkpoint waits
        .Add("worker_comm_s", 0.0);
  }
  if (!result.error.empty()) summary.Add("error", result.error);
  // the build and machine that trained this session (report.md shows them)
  const Provenance& build = ThisBuild();
  summary.Add("version", build.version)
      .Add("git_commit", build.git_commit)
      .Add("git_dirty", build.git_dirty)
      .Add("compiler", build.compiler)
      .Add("compiler_flags", build.compiler_flags)
      .Add("cpu_model", build.cpu_model)
      .Add("nproc", build.nproc);
  return summary.ToString();
}

void WriteSummary(const std::string& run_dir, const io::Config& config, const std::string& model_signature,
                  bool resumed, const TrainResult& result) {
  io::WriteFileAtomic((std::filesystem::path(run_dir) / "summary.json").string(),
                      SummaryJson(config, model_signature, resumed, result));
}

}  // namespace asyncrl::runtime
