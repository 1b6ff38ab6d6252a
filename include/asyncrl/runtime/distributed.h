// Many processes (MPI ranks) training one model asynchronously (issue 21, docs/DISTRIBUTED.md).
//
// Each rank runs the ordinary session: runtime.threads Hogwild workers on the rank's own
// ParamServer, none of which ever calls MPI. One communication thread per rank (the only
// thread that calls MPI while a session runs: MPI_THREAD_SERIALIZED) moves what the workers
// did between the ranks:
//
//   rank r > 0 (a follower), every mpi.exchange_every_ms:
//     L  <- its local parameters (racy copy)      up: delta = L - B, its steps, updates,
//     send delta, counters, finished episodes,        episodes, loss statistics, stop reason
//          loss statistics -> rank 0
//     G  <- the global parameters (the reply)     down: G, global T and updates, the stop
//     local += G - L  (its workers' updates since     flag, a checkpoint request, the target
//          L survive), B <- G                          network when rank 0 made a new one
//   rank 0 (the leader): its ParamServer is the global one. Its own workers apply to it as
//     today; its communication thread adds each follower's delta to it as one more
//     Hogwild writer, adds the follower's steps to the global counters (the DQN target copy
//     and the step limit follow from T as in one process), and records its episodes in
//     the one episode book (episodes.csv, mean100, the target stop).
//
// Only rank 0 writes the run directory. A checkpoint is one file written by rank 0: every
// rank pauses its workers, ships its last delta and its workers' state, and rank 0 writes the
// global parameters, statistics, counters and all R x threads workers (sections
// worker/<rank * threads + i>) at once: it is complete or absent.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "asyncrl/io/config.h"
#include "asyncrl/runtime/run_state.h"
#include "asyncrl/runtime/trainer.h"
#include "asyncrl/runtime/worker_link.h"

namespace asyncrl::runtime {

// ---- the world: which rank of how many this process is ----

struct World {
  int rank = 0;
  int size = 1;
};
// Whether this binary was built with MPI (CMake ASYNCRL_WITH_MPI).
bool BuiltWithMpi();
// MPI_Init_thread (MPI_THREAD_SERIALIZED) when the build has MPI and this process was
// started by a launcher (mpirun, srun: OMPI_COMM_WORLD_SIZE, PMI_SIZE or PMIX_RANK set);
// otherwise nothing, and the world is one rank. Idempotent.
void InitWorld(int* argc, char*** argv);
const World& TheWorld();
// MPI_Finalize (or, after a lost peer, MPI_Abort: a finalize would wait for the dead rank).
void FinalizeWorld(int exit_code);
// Set by the communication thread when a peer stopped answering.
void MarkPeerLost();
// Set when a multi-rank session has ended normally on this rank (its last exchange made):
// FinalizeWorld then waits for every rank, so none exits before rank 0 is done.
void MarkSessionEnded();

// Start-time collectives (main thread, before any session thread; one-rank world: identity).
// rank 0's bytes on every rank
std::string BroadcastFromRoot(const std::string& bytes);
// Every rank's `value` of `what` (a hash of the resolved config, the build) must equal rank
// 0's; otherwise every rank throws InputError naming the ranks that differ.
void CheckSameOnAllRanks(const std::string& what, const std::string& value);
// The resolved config and the build (version, commit, compiler, flags) checked this way.
void CheckSameJob(const io::Config& resolved);

// ---- the exchange ----

using Sections = std::vector<std::pair<std::string, std::vector<uint8_t>>>;

// The communication thread of a rank and the protocol above. The session owns one when the
// world has more than one rank, and calls it from its main thread; only its own thread
// calls MPI between Start() and Shutdown().
class Comm {
 public:
  // Serialises this rank's workers for a checkpoint (sections named worker/<global id>):
  // paused = true with every worker at a pause of generation `generation`, false with all
  // stopped.
  using SaveWorkers = std::function<void(bool paused, int64_t generation, Sections* out)>;
  // This rank's loss, staleness and phase statistics since the last call (followers).
  using TakeStats = std::function<IntervalStats()>;

  Comm(const io::Config& config, RunState& state, const World& world, SaveWorkers save_workers, TakeStats take_stats);
  ~Comm();
  Comm(const Comm&) = delete;
  Comm& operator=(const Comm&) = delete;

  bool leader() const { return world_.rank == 0; }

  // Before the workers start. A follower makes its first exchange here (its parameters and
  // counters become the global ones; InputError-free, throws std::runtime_error when rank 0
  // does not answer within mpi.start_timeout_s); then the thread starts.
  void Start();

  // Rank 0, its own workers paused (final: stopped): waits until every follower has paused
  // its workers (or stopped, final) and sent its delta and workers. false and *why when a
  // rank is lost or does not answer within mpi.peer_timeout_s: the checkpoint is not
  // written (a partial one would not be a checkpoint of the job).
  bool Gather(bool final, int64_t generation, Sections* out, std::string* why);
  // Rank 0, after the snapshot: the paused followers go on.
  void Release();
  // Rank 0: the followers' statistics since the last call (metrics.csv aggregates them).
  IntervalStats TakeRemoteStats();

  // A follower, its workers stopped: the last exchange (its workers' state for rank 0's final
  // checkpoint), then the thread ends. Rank 0: the thread ends once every follower has
  // sent its last exchange (or is lost).
  void Finish();

  DistributedFigures Figures();

  // Deterministic test mode (tests/mpi/ps_arith.cc): no thread; the caller makes every
  // exchange, so the same gradients in the same order give the same parameters.
  // StartManual: a follower's first exchange (rank 0: nothing); ExchangeNow: one follower
  // exchange; ServeOne: rank 0 handles one message of rank `from`. false: no answer in time.
  void StartManual();
  bool ExchangeNow();
  bool ServeOne(int from, double timeout_s);

 private:
  void LeaderLoop();
  void FollowerLoop();
  void HandleUp(int from, std::vector<uint8_t>& bytes);
  void SendDown(int to);
  // one follower exchange of the given kind; false when rank 0 did not answer in time
  bool Exchange(int kind, const Sections* sections, double timeout_s);
  void CheckPeers();
  void LoseRank(int rank, const std::string& message);

  const io::Config& config_;
  RunState& state_;
  const World world_;
  const SaveWorkers save_workers_;
  const TakeStats take_stats_;
  const size_t n_;
  const int threads_;
  std::thread thread_;

  // owned by the communication thread (and by Start() before it exists)
  std::vector<float> base_, snap_, pulled_, pulled_aux_;
  std::vector<uint8_t> up_, down_;
  int64_t own_steps_sent_ = 0, own_updates_sent_ = 0, nonfinite_sent_ = 0;
  int64_t foreign_steps_ = 0, foreign_updates_ = 0;
  int64_t pull_updates_ = 0;  // global updates at the last pull (follower)
  uint64_t aux_version_ = 0;  // follower: target copies of rank 0 it has
  int64_t done_generation_ = 0;
  std::vector<EpisodeRow> episode_rows_;
  double exchange_ms_sum_ = 0.0;
  int64_t exchanges_ = 0, bytes_ = 0;
  double session_start_ = 0.0;
  int64_t own_steps_start_ = 0;  // follower: its own steps when the session started
  int64_t steps_start_ = 0;      // rank 0: T when the session started

  // rank 0, per follower (guarded by mu_)
  struct Peer {
    double last_heard = 0.0;   // state_.Elapsed() of its last message
    bool held = false;         // its reply waits for Release()
    int64_t checkpointed = 0;  // generation of its last checkpoint message
    bool final = false, lost = false;
    Sections sections;        // its workers of the pending checkpoint
    int64_t aux_version = 0;  // target copies it has
    int64_t pull_updates = 0;
    int64_t bytes = 0, exchanges = 0;
    double steps_per_s = 0.0, comm_cpu_share = 0.0, exchange_ms = 0.0;
  };
  std::mutex mu_;  // guards peers_, remote_stats_, staleness_, requested_, release_, finishing_
  std::condition_variable cv_;
  std::vector<Peer> peers_;
  IntervalStats remote_stats_;
  std::vector<int64_t> staleness_;
  int64_t requested_ = 0;  // checkpoint generation asked of the followers
  bool release_ = false;
  bool finishing_ = false;
  std::atomic<bool> done_{false};  // atomic: the thread's loop ends
  double comm_cpu_share_ = 0.0;    // written by the thread before it ends
};

}  // namespace asyncrl::runtime
