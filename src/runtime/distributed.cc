#include "asyncrl/runtime/distributed.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "asyncrl/optim/param_server.h"
#include "asyncrl/util/build_info.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/sha256.h"

#if defined(ASYNCRL_WITH_MPI)
#include <mpi.h>
#endif

namespace asyncrl::runtime {
namespace {

World g_world;
bool g_initialised = false;
std::atomic<bool> g_peer_lost{false};
std::atomic<bool> g_session_ended{false};

// message kinds, follower -> rank 0
constexpr uint8_t kExchangeMsg = 1;
constexpr uint8_t kCheckpointMsg = 2;
constexpr uint8_t kFinalMsg = 3;
// MPI tags
constexpr int kTagUp = 21;
constexpr int kTagDown = 22;

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void WriteStats(ByteWriter& w, const IntervalStats& s) {
  w.WriteF64(s.policy_loss);
  w.WriteF64(s.value_loss);
  w.WriteF64(s.entropy);
  w.WriteF64(s.grad_norm);
  w.WriteI64(s.samples);
  w.WriteI64(s.updates);
  for (int p = 0; p < algo::kNumPhases; ++p) w.WriteU64(s.phase_ticks[p]);
  w.WriteI64(s.iterations);
  w.WriteI64(s.timed_iterations);
  w.WriteU64(s.wait_ticks);
  // the staleness histogram, sparse: most buckets are empty
  uint32_t nonzero = 0;
  for (int64_t c : s.staleness) nonzero += c != 0 ? 1 : 0;
  w.WriteU32(nonzero);
  for (size_t i = 0; i < s.staleness.size(); ++i) {
    if (s.staleness[i] == 0) continue;
    w.WriteU32(static_cast<uint32_t>(i));
    w.WriteI64(s.staleness[i]);
  }
}

IntervalStats ReadStats(ByteReader& r) {
  IntervalStats s;
  s.policy_loss = r.ReadF64();
  s.value_loss = r.ReadF64();
  s.entropy = r.ReadF64();
  s.grad_norm = r.ReadF64();
  s.samples = r.ReadI64();
  s.updates = r.ReadI64();
  for (int p = 0; p < algo::kNumPhases; ++p) s.phase_ticks[p] = r.ReadU64();
  s.iterations = r.ReadI64();
  s.timed_iterations = r.ReadI64();
  s.wait_ticks = r.ReadU64();
  const uint32_t nonzero = r.ReadU32();
  for (uint32_t k = 0; k < nonzero; ++k) {
    const uint32_t i = r.ReadU32();
    if (i >= s.staleness.size()) r.Fail(Format("staleness bucket ", i));
    s.staleness[i] = r.ReadI64();
  }
  return s;
}

void WriteFloats(ByteWriter& w, const float* p, size_t n) {
  w.WriteU64(n);
  w.WriteRaw({reinterpret_cast<const uint8_t*>(p), n * sizeof(float)});
}

void ReadFloats(ByteReader& r, float* out, size_t n) {
  const uint64_t got = r.ReadU64();
  if (got != n) r.Fail(Format(got, " floats, expected ", n));
  const auto bytes = r.ReadRaw(n * sizeof(float));
  std::memcpy(out, bytes.data(), bytes.size());
}

void WriteSections(ByteWriter& w, const Sections* sections) {
  w.WriteU32(sections != nullptr ? static_cast<uint32_t>(sections->size()) : 0);
  if (sections == nullptr) return;
  for (const auto& [name, bytes] : *sections) {
    w.WriteString(name);
    w.WriteBlob(bytes);
  }
}

void ReadSections(ByteReader& r, Sections* out) {
  const uint32_t n = r.ReadU32();
  out->clear();
  for (uint32_t i = 0; i < n; ++i) {
    std::string name = r.ReadString();
    const auto blob = r.ReadBlob();
    out->emplace_back(std::move(name), std::vector<uint8_t>(blob.begin(), blob.end()));
  }
}

double Quantile(std::vector<int64_t> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return static_cast<double>(v[std::clamp<size_t>(rank, 1, v.size()) - 1]);
}

#if defined(ASYNCRL_WITH_MPI)
void SendBytes(const std::vector<uint8_t>& bytes, int to, int tag) {
  if (bytes.size() > static_cast<size_t>(INT32_MAX)) {
    throw std::runtime_error(Format("an MPI message of ", bytes.size(), " bytes is over the 2 GiB limit"));
  }
  // not MPI_Send: a large message waits for the receiver to post its receive, and OpenMPI's
  // blocking send spins meanwhile (a follower's thread spent a fifth of a core in it over
  // TCP); a test between sleeps that double from 20 us to 1 ms waits without the spin
  MPI_Request request = MPI_REQUEST_NULL;
  MPI_Isend(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD, &request);
  int64_t pause_us = 20;
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::microseconds(pause_us));
    pause_us = std::min<int64_t>(2 * pause_us, 1000);
  }
}

// A message from `from` (MPI_ANY_SOURCE: any) with `tag`, waiting at most timeout_s
// (< 0: only what is there now). Returns the sender, or -1 when none came.
//
// Between probes it sleeps 50 us, doubling up to 1 ms while nothing comes: a probe runs
// MPI's progress engine, which over TCP is system calls (epoll) that cost ~60 us each on this
// VM; probing every 200 us cost the communication thread a third of a core over TCP
// (rank_comm_cpu_share 0.33-0.37, LunarLander 2 x 8 threads, 2026-12-24) that the workers
// of a 2-core machine then lacked. A reply is due within a millisecond or two; an exchange
// every mpi.exchange_every_ms (20 ms): 1 ms of extra latency at most.
int ReceiveBytes(std::vector<uint8_t>* bytes, int from, int tag, double timeout_s) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(timeout_s, 0.0));
  int64_t pause_us = 50;
  while (true) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(from, tag, MPI_COMM_WORLD, &flag, &status);
    if (flag) {
      int count = 0;
      MPI_Get_count(&status, MPI_BYTE, &count);
      bytes->resize(static_cast<size_t>(count));
      MPI_Recv(bytes->data(), count, MPI_BYTE, status.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      return status.MPI_SOURCE;
    }
    const auto now = std::chrono::steady_clock::now();
    if (timeout_s < 0 || now >= deadline) return -1;
    std::this_thread::sleep_for(
        std::min(std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::microseconds(pause_us)),
                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(deadline - now)));
    pause_us = std::min<int64_t>(2 * pause_us, 1000);
  }
}
#endif

// The communication thread is latency-bound and nearly idle: on a node whose cores the
// workers keep busy, each of its wake-ups otherwise waits behind them for a time slice (an
// exchange round trip of ~250 ms instead of ~1 ms on this 2-core machine under load). It
// asks for a nice value 10 below the workers'; without the privilege to lower it (not root,
// no CAP_SYS_NICE) it stays where it is, which is only slower.
void RaiseThreadPriority() {
  const auto tid = static_cast<id_t>(syscall(SYS_gettid));
  errno = 0;
  const int nice_now = getpriority(PRIO_PROCESS, tid);
  if (errno == 0) setpriority(PRIO_PROCESS, tid, std::max(-20, nice_now - 10));
}

}  // namespace

// ---- the world ----

bool BuiltWithMpi() {
#if defined(ASYNCRL_WITH_MPI)
  return true;
#else
  return false;
#endif
}

void InitWorld(int* argc, char*** argv) {
  if (g_initialised) return;
  g_initialised = true;
#if defined(ASYNCRL_WITH_MPI)
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMI_SIZE") != nullptr ||
                        std::getenv("PMIX_RANK") != nullptr;
  if (!launched) return;
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &g_world.rank);
  MPI_Comm_size(MPI_COMM_WORLD, &g_world.size);
  if (provided < MPI_THREAD_SERIALIZED && g_world.size > 1) {
    if (g_world.rank == 0) {
      std::fprintf(stderr, "asyncrl: this MPI library gives thread level %d, asyncrl needs MPI_THREAD_SERIALIZED\n",
                   provided);
    }
    MPI_Abort(MPI_COMM_WORLD, 2);
  }
#else
  (void)argc;
  (void)argv;
#endif
}

const World& TheWorld() { return g_world; }

void MarkPeerLost() { g_peer_lost.store(true); }
void MarkSessionEnded() { g_session_ended.store(true); }

void FinalizeWorld(int exit_code) {
#if defined(ASYNCRL_WITH_MPI)
  int initialised = 0, finalised = 0;
  MPI_Initialized(&initialised);
  MPI_Finalized(&finalised);
  if (!initialised || finalised) return;
  std::fflush(stdout);
  std::fflush(stderr);
  if (g_peer_lost.load()) MPI_Abort(MPI_COMM_WORLD, exit_code != 0 ? exit_code : 1);
  // mpirun ends the whole job as soon as one rank exits non-zero (130 after a signal): no
  // rank leaves before rank 0 has written its final checkpoint, summary and report
  // (only after a session every rank finished: a rank that failed before it exits at once)
  if (g_world.size > 1 && g_session_ended.load()) MPI_Barrier(MPI_COMM_WORLD);
  MPI_Finalize();
#else
  (void)exit_code;
#endif
}

std::string BroadcastFromRoot(const std::string& bytes) {
#if defined(ASYNCRL_WITH_MPI)
  if (g_world.size <= 1) return bytes;
  uint64_t n = bytes.size();
  MPI_Bcast(&n, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
  std::string out = g_world.rank == 0 ? bytes : std::string(n, '\0');
  constexpr uint64_t kChunk = uint64_t{1} << 30;
  for (uint64_t off = 0; off < n; off += kChunk) {
    MPI_Bcast(out.data() + off, static_cast<int>(std::min(kChunk, n - off)), MPI_BYTE, 0, MPI_COMM_WORLD);
  }
  return out;
#else
  return bytes;
#endif
}

void CheckSameOnAllRanks(const std::string& what, const std::string& value) {
#if defined(ASYNCRL_WITH_MPI)
  if (g_world.size <= 1) return;
  const std::string root = BroadcastFromRoot(value);
  int differs = root != value ? 1 : 0;
  std::vector<int> all(static_cast<size_t>(g_world.size), 0);
  MPI_Allgather(&differs, 1, MPI_INT, all.data(), 1, MPI_INT, MPI_COMM_WORLD);
  std::string ranks;
  for (int r = 0; r < g_world.size; ++r) {
    if (all[static_cast<size_t>(r)] != 0) ranks += (ranks.empty() ? "" : ", ") + std::to_string(r);
  }
  if (!ranks.empty()) {
    auto hash = [](const std::string& s) { return Sha256::Hex(s.data(), s.size()).substr(0, 12); };
    throw InputError(Format("rank ", ranks, " started with a different ", what, " than rank 0 (SHA-256 ",
                            hash(root), " on rank 0, ", hash(value), " on rank ", g_world.rank,
                            "; every rank must run the same build with the same config and options)"));
  }
#else
  (void)what;
  (void)value;
#endif
}

void CheckSameJob(const io::Config& resolved) {
  if (g_world.size <= 1) return;
  const std::string yaml = io::ToYaml(resolved);
  CheckSameOnAllRanks("config", yaml);
  const Provenance& b = ThisBuild();
  CheckSameOnAllRanks("build",
                      b.version + "|" + b.git_commit + "|" + (b.git_dirty ? "dirty" : "clean") + "|" + b.compiler +
                          "|" + b.compiler_flags);
}

// ---- the exchange ----

Comm::Comm(const io::Config& config, RunState& state, const World& world, SaveWorkers save_workers,
           TakeStats take_stats)
    : config_(config),
      state_(state),
      world_(world),
      save_workers_(std::move(save_workers)),
      take_stats_(std::move(take_stats)),
      n_(state.server.size()),
      threads_(config.runtime.threads),
      base_(n_),
      snap_(n_),
      pulled_(n_),
      peers_(static_cast<size_t>(world.size)) {
  if (state_.server.has_aux()) pulled_aux_.resize(n_);
  // a follower's target network is rank 0's (see Exchange); its own periodic copy is off
  if (!leader()) state_.server.SetAuxExternal(true);
}

Comm::~Comm() {
  done_.store(true);
  if (thread_.joinable()) thread_.join();
}

void Comm::Start() {
#if defined(ASYNCRL_WITH_MPI)
  session_start_ = state_.Elapsed();
  if (leader()) {
    steps_start_ = state_.server.global_steps();
    for (auto& p : peers_) p.last_heard = session_start_;
    thread_ = std::thread([this] {
      RaiseThreadPriority();
      LeaderLoop();
    });
    return;
  }
  // the first exchange, before the workers start: nothing to send yet, the global
  // parameters and counters to take
  state_.server.Sync(base_.data());
  // the counters restored from a checkpoint are the global ones, not steps of this rank
  own_steps_sent_ = own_steps_start_ = state_.server.global_steps();
  own_updates_sent_ = state_.server.updates();
  nonfinite_sent_ = state_.nonfinite_updates.load();
  if (!Exchange(kExchangeMsg, nullptr, config_.mpi.start_timeout_s)) {
    throw std::runtime_error(Format("rank ", world_.rank, ": rank 0 did not answer within mpi.start_timeout_s = ",
                                    config_.mpi.start_timeout_s, " s"));
  }
  thread_ = std::thread([this] {
    RaiseThreadPriority();
    FollowerLoop();
  });
#endif
}

void Comm::StartManual() {
  session_start_ = state_.Elapsed();
  if (leader()) {
    steps_start_ = state_.server.global_steps();
    return;
  }
  state_.server.Sync(base_.data());
  own_steps_sent_ = own_steps_start_ = state_.server.global_steps();
  own_updates_sent_ = state_.server.updates();
  nonfinite_sent_ = state_.nonfinite_updates.load();
  if (!Exchange(kExchangeMsg, nullptr, config_.mpi.start_timeout_s)) {
    throw std::runtime_error(Format("rank ", world_.rank, ": rank 0 did not answer"));
  }
}

bool Comm::ExchangeNow() { return Exchange(kExchangeMsg, nullptr, config_.mpi.peer_timeout_s); }

bool Comm::ServeOne(int from, double timeout_s) {
#if defined(ASYNCRL_WITH_MPI)
  std::vector<uint8_t> bytes;
  if (ReceiveBytes(&bytes, from, kTagUp, timeout_s) != from) return false;
  HandleUp(from, bytes);
  return true;
#else
  (void)from;
  (void)timeout_s;
  return false;
#endif
}

// ---- follower ----

bool Comm::Exchange(int kind, const Sections* sections, double timeout_s) {
#if defined(ASYNCRL_WITH_MPI)
  optim::ParamServer& server = state_.server;
  const auto t0 = std::chrono::steady_clock::now();
  // what this rank's own workers did since the last exchange
  server.Sync(snap_.data());
  const int64_t t_at_send = server.global_steps();
  const int64_t u_at_send = server.updates();
  const int64_t own_steps = t_at_send - foreign_steps_;
  const int64_t own_updates = u_at_send - foreign_updates_;
  const int64_t nonfinite = state_.nonfinite_updates.load();
  state_.episodes.Take(&episode_rows_);
  const IntervalStats stats = take_stats_ ? take_stats_() : IntervalStats{};
  ByteWriter w(std::move(up_));
  w.WriteU8(static_cast<uint8_t>(kind));
  w.WriteI64(done_generation_);
  w.WriteI64(own_steps - own_steps_sent_);
  w.WriteI64(own_updates - own_updates_sent_);
  w.WriteI64(nonfinite - nonfinite_sent_);
  w.WriteI64(pull_updates_);
  w.WriteU64(aux_version_);
  w.WriteI32(static_cast<int32_t>(state_.control.reason()));
  w.WriteString(state_.control.stopping() ? state_.control.error() : std::string());
  w.WriteU32(static_cast<uint32_t>(episode_rows_.size()));
  for (const EpisodeRow& e : episode_rows_) {
    w.WriteI32(world_.rank * threads_ + e.worker);
    w.WriteF64(e.ret);
    w.WriteI64(e.length);
  }
  WriteStats(w, stats);
  const double session_s = std::max(1e-9, state_.Elapsed() - session_start_);
  w.WriteF64(static_cast<double>(own_steps - own_steps_start_) / session_s);
  w.WriteF64(ThreadCpuSeconds() / session_s);
  w.WriteF64(exchanges_ > 0 ? exchange_ms_sum_ / static_cast<double>(exchanges_) : 0.0);
  w.WriteI64(bytes_);
  // the delta since the last pull: what this rank's workers changed
  std::vector<float>& delta = pulled_;  // reused as scratch until the reply overwrites it
  optim::DeltaRacy(delta.data(), snap_.data(), base_.data(), n_);
  WriteFloats(w, delta.data(), n_);
  WriteSections(w, sections);
  up_ = w.Take();
  SendBytes(up_, 0, kTagUp);
  bytes_ += static_cast<int64_t>(up_.size());
  own_steps_sent_ = own_steps;
  own_updates_sent_ = own_updates;
  nonfinite_sent_ = nonfinite;

  if (ReceiveBytes(&down_, 0, kTagDown, timeout_s) < 0) return false;
  bytes_ += static_cast<int64_t>(down_.size());
  ByteReader r(down_, Format("rank ", world_.rank, ": rank 0's reply"));
  const int64_t global_steps = r.ReadI64();
  const int64_t global_updates = r.ReadI64();
  const auto stop = static_cast<StopReason>(r.ReadI32());
  const std::string error = r.ReadString();
  const int64_t requested = r.ReadI64();
  const uint64_t aux_version = r.ReadU64();
  const bool has_aux = r.ReadBool();
  if (has_aux) ReadFloats(r, pulled_aux_.data(), n_);
  ReadFloats(r, pulled_.data(), n_);
  r.ExpectEnd();
  // the local parameters: the global ones plus what the workers did since the snapshot
  optim::RebaseRacy(server.params(), pulled_.data(), snap_.data(), n_);
  std::memcpy(base_.data(), pulled_.data(), n_ * sizeof(float));
  pull_updates_ = global_updates;
  // the local counters: the global ones plus the own steps since the send
  const int64_t add_steps = global_steps - t_at_send, add_updates = global_updates - u_at_send;
  server.AddForeign(add_steps, add_updates);
  foreign_steps_ += add_steps;
  foreign_updates_ += add_updates;
  if (has_aux && server.has_aux()) {
    optim::CopyRacy(server.aux(), pulled_aux_.data(), n_);
    aux_version_ = aux_version;
  }
  if (stop != StopReason::kNone) {
    if (!error.empty()) state_.control.RecordError(error);
    state_.control.RequestStop(stop);
  }
  bool finishing = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    finishing = finishing_;
  }
  if (requested > done_generation_ && kind == kExchangeMsg && !finishing) {
    // rank 0 checkpoints: pause this rank's workers, ship their state with the last delta,
    // and wait (rank 0 holds the reply) until its snapshot is taken
    state_.control.PauseAll();
    Sections mine;
    save_workers_(true, state_.control.pause_generation(), &mine);
    done_generation_ = requested;
    const bool ok = Exchange(kCheckpointMsg, &mine, config_.mpi.peer_timeout_s * 3);
    state_.control.ReleaseAll();
    if (!ok) return false;
  }
  ++exchanges_;
  exchange_ms_sum_ += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return true;
#else
  (void)kind;
  (void)sections;
  (void)timeout_s;
  return false;
#endif
}

void Comm::FollowerLoop() {
  const auto every = std::chrono::duration<double, std::milli>(config_.mpi.exchange_every_ms);
  auto next = std::chrono::steady_clock::now();
  while (true) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(every);
    bool finishing = false;
    while (std::chrono::steady_clock::now() < next) {
      {
        std::lock_guard<std::mutex> lock(mu_);
        finishing = finishing_;
      }
      if (finishing || done_.load()) break;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
    if (done_.load()) return;
    {
      std::lock_guard<std::mutex> lock(mu_);
      finishing = finishing_;
    }
    if (finishing) {
      // every worker has stopped: their state goes with the last exchange
      Sections mine;
      save_workers_(false, 0, &mine);
      if (!Exchange(kFinalMsg, &mine, config_.mpi.peer_timeout_s * 3)) {
        LoseRank(0, Format("rank ", world_.rank, ": rank 0 did not answer the last exchange within ",
                           config_.mpi.peer_timeout_s * 3, " s"));
      }
      return;
    }
    if (!Exchange(kExchangeMsg, nullptr, config_.mpi.peer_timeout_s)) {
      LoseRank(0, Format("rank ", world_.rank, ": lost rank 0 (no answer for ", config_.mpi.peer_timeout_s,
                         " s, mpi.peer_timeout_s)"));
      return;
    }
    if (std::chrono::steady_clock::now() > next + std::chrono::seconds(1)) next = std::chrono::steady_clock::now();
  }
}

void Comm::LoseRank(int rank, const std::string& message) {
  MarkPeerLost();
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (rank < static_cast<int>(peers_.size())) peers_[static_cast<size_t>(rank)].lost = true;
  }
  cv_.notify_all();
  std::fprintf(stderr, "asyncrl: %s\n", message.c_str());
  state_.control.RecordError(message);
  state_.control.RequestStop(StopReason::kError);
  state_.control.ReleaseAll();
}

// ---- rank 0 ----

void Comm::LeaderLoop() {
#if defined(ASYNCRL_WITH_MPI)
  std::vector<uint8_t> bytes;
  int64_t idle_us = 50;
  while (!done_.load()) {
    bool release = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      release = release_;
      release_ = false;
    }
    if (release) {
      for (int r = 1; r < world_.size; ++r) {
        bool held = false;
        {
          std::lock_guard<std::mutex> lock(mu_);
          held = peers_[static_cast<size_t>(r)].held;
          peers_[static_cast<size_t>(r)].held = false;
        }
        if (held) SendDown(r);
      }
    }
    // only what is there now; while nothing comes the pause doubles from 50 us to 2 ms (a
    // follower writes every mpi.exchange_every_ms; see ReceiveBytes for what a probe costs)
    const int from = ReceiveBytes(&bytes, MPI_ANY_SOURCE, kTagUp, -1.0);
    if (from > 0) {
      HandleUp(from, bytes);
      idle_us = 50;
    } else {
      CheckPeers();
      std::this_thread::sleep_for(std::chrono::microseconds(idle_us));
      idle_us = std::min<int64_t>(2 * idle_us, 2000);
    }
    bool all_final = true;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (int r = 1; r < world_.size; ++r) {
        const Peer& p = peers_[static_cast<size_t>(r)];
        all_final = all_final && (p.final || p.lost);
      }
      if (all_final && finishing_) break;
    }
  }
  comm_cpu_share_ = ThreadCpuSeconds() / std::max(1e-9, state_.Elapsed() - session_start_);
#endif
}

void Comm::CheckPeers() {
  const double now = state_.Elapsed();
  for (int r = 1; r < world_.size; ++r) {
    double silent = 0.0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      const Peer& p = peers_[static_cast<size_t>(r)];
      if (p.final || p.lost || p.held) continue;
      silent = now - p.last_heard;
    }
    if (silent > config_.mpi.peer_timeout_s) {
      LoseRank(r, Format("lost rank ", r, ": no message for ", io::FormatDouble(std::round(silent * 10) / 10),
                         " s (mpi.peer_timeout_s = ", config_.mpi.peer_timeout_s,
                         "); the final checkpoint is not written, the newest complete one stays"));
    }
  }
}

void Comm::HandleUp(int from, std::vector<uint8_t>& bytes) {
  optim::ParamServer& server = state_.server;
  ByteReader r(bytes, Format("rank ", from, "'s exchange"));
  const uint8_t kind = r.ReadU8();
  const int64_t generation = r.ReadI64();
  const int64_t steps = r.ReadI64();
  const int64_t updates = r.ReadI64();
  const int64_t nonfinite = r.ReadI64();
  const int64_t pull_updates = r.ReadI64();
  const uint64_t aux_version = r.ReadU64();
  const auto stop = static_cast<StopReason>(r.ReadI32());
  const std::string error = r.ReadString();
  const uint32_t episodes = r.ReadU32();
  struct Ep {
    int worker;
    double ret;
    int64_t length;
  };
  std::vector<Ep> eps(episodes);
  for (auto& e : eps) {
    e.worker = r.ReadI32();
    e.ret = r.ReadF64();
    e.length = r.ReadI64();
  }
  const IntervalStats stats = ReadStats(r);
  const double steps_per_s = r.ReadF64();
  const double cpu_share = r.ReadF64();
  const double exchange_ms = r.ReadF64();
  r.ReadI64();  // the follower's own byte count (rank 0 counts the same bytes)
  // the follower's delta: one more Hogwild writer of the global parameters
  const uint64_t count = r.ReadU64();
  if (count != n_) r.Fail(Format(count, " floats, expected ", n_));
  const auto delta = r.ReadRaw(n_ * sizeof(float));
  std::memcpy(snap_.data(), delta.data(), delta.size());
  const int64_t staleness = server.updates() - pull_updates;
  optim::AddRacy(server.params(), snap_.data(), n_);
  // its steps: the global T moves on (the target copy and the step limit follow from it)
  server.AddForeign(0, updates);
  const int64_t t = server.AddSteps(steps);
  foreign_steps_ += steps;
  state_.nonfinite_updates.fetch_add(nonfinite);
  state_.CheckStepLimit(t);
  const double wall = state_.Elapsed();
  const int rank_of = from;
  for (const Ep& e : eps) state_.episodes.Finished(e.worker, e.ret, e.length, t, wall, rank_of);
  if (stop != StopReason::kNone) {
    if (!error.empty()) state_.control.RecordError(Format("rank ", from, ": ", error));
    state_.control.RequestStop(stop);
  }
  Sections sections;
  ReadSections(r, &sections);
  r.ExpectEnd();
  {
    std::lock_guard<std::mutex> lock(mu_);
    Peer& p = peers_[static_cast<size_t>(from)];
    p.last_heard = wall;
    p.aux_version = static_cast<int64_t>(aux_version);
    p.bytes += static_cast<int64_t>(bytes.size());
    // the first exchange of a session pulls what a fresh rank starts from: no staleness sample
    if (p.exchanges > 0) staleness_.push_back(std::max<int64_t>(staleness, 0));
    ++p.exchanges;
    p.steps_per_s = steps_per_s;
    p.comm_cpu_share = cpu_share;
    p.exchange_ms = exchange_ms;
    remote_stats_.Add(stats);
    if (kind == kCheckpointMsg) {
      p.checkpointed = generation;
      p.sections = std::move(sections);
      p.held = true;
    } else if (kind == kFinalMsg) {
      p.final = true;
      p.sections = std::move(sections);
    }
  }
  cv_.notify_all();
  (void)kExchangeMsg;
  bool held = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    held = peers_[static_cast<size_t>(from)].held;
  }
  if (!held) SendDown(from);
}

void Comm::SendDown(int to) {
#if defined(ASYNCRL_WITH_MPI)
  optim::ParamServer& server = state_.server;
  int64_t requested = 0, peer_aux = 0, peer_bytes = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    requested = requested_;
    peer_aux = peers_[static_cast<size_t>(to)].aux_version;
  }
  ByteWriter w(std::move(down_));
  w.WriteI64(server.global_steps());
  w.WriteI64(server.updates());
  const StopReason stop = state_.control.reason();
  w.WriteI32(static_cast<int32_t>(stop));
  w.WriteString(stop != StopReason::kNone ? state_.control.error() : std::string());
  w.WriteI64(requested);
  const int64_t copies = server.aux_copies();
  const bool send_aux =
      server.has_aux() && server.aux_options().kind == optim::AuxOptions::Kind::kPeriodicCopy && copies != peer_aux;
  w.WriteU64(static_cast<uint64_t>(copies));
  w.WriteBool(send_aux);
  if (send_aux) {
    optim::CopyRacy(pulled_.data(), server.aux(), n_);
    WriteFloats(w, pulled_.data(), n_);
  }
  server.Sync(pulled_.data());
  WriteFloats(w, pulled_.data(), n_);
  down_ = w.Take();
  SendBytes(down_, to, kTagDown);
  peer_bytes = static_cast<int64_t>(down_.size());
  std::lock_guard<std::mutex> lock(mu_);
  peers_[static_cast<size_t>(to)].bytes += peer_bytes;
#else
  (void)to;
#endif
}

bool Comm::Gather(bool final, int64_t generation, Sections* out, std::string* why) {
  std::unique_lock<std::mutex> lock(mu_);
  if (!final) requested_ = generation;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.mpi.peer_timeout_s * 3);
  auto ready = [&] {
    for (int r = 1; r < world_.size; ++r) {
      const Peer& p = peers_[static_cast<size_t>(r)];
      if (p.lost) return true;
      if (final ? !p.final : !(p.final || p.checkpointed == generation)) return false;
    }
    return true;
  };
  if (!cv_.wait_until(lock, deadline, ready)) {
    std::string missing;
    for (int r = 1; r < world_.size; ++r) {
      const Peer& p = peers_[static_cast<size_t>(r)];
      if (final ? !p.final : !(p.final || p.checkpointed == generation)) {
        missing += (missing.empty() ? "" : ", ") + std::to_string(r);
      }
    }
    *why = "rank " + missing + " did not send its workers within " + io::FormatDouble(config_.mpi.peer_timeout_s * 3) +
           " s";
    return false;
  }
  for (int r = 1; r < world_.size; ++r) {
    const Peer& p = peers_[static_cast<size_t>(r)];
    if (p.lost) {
      *why = "rank " + std::to_string(r) + " was lost";
      return false;
    }
  }
  for (int r = 1; r < world_.size; ++r) {
    Peer& p = peers_[static_cast<size_t>(r)];
    // a final message's sections serve every later checkpoint of the session: copied
    if (p.final) {
      out->insert(out->end(), p.sections.begin(), p.sections.end());
    } else {
      for (auto& s : p.sections) out->push_back(std::move(s));
      p.sections.clear();
    }
  }
  return true;
}

void Comm::Release() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    release_ = true;
  }
}

IntervalStats Comm::TakeRemoteStats() {
  std::lock_guard<std::mutex> lock(mu_);
  IntervalStats s = remote_stats_;
  remote_stats_ = {};
  return s;
}

void Comm::Finish() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    finishing_ = true;
  }
  if (!leader()) {
    if (thread_.joinable()) thread_.join();
    return;
  }
  // rank 0: the thread ends once every follower sent its last exchange (Gather(final) has
  // waited for them) or was lost; a thread still waiting after that is told to end
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.mpi.peer_timeout_s * 3);
  while (thread_.joinable()) {
    bool all = true;
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (int r = 1; r < world_.size; ++r)
        all = all && (peers_[static_cast<size_t>(r)].final || peers_[static_cast<size_t>(r)].lost);
    }
    if (all || std::chrono::steady_clock::now() > deadline) {
      done_.store(true);
      thread_.join();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

DistributedFigures Comm::Figures() {
  DistributedFigures f;
  f.ranks = world_.size;
  f.threads_per_rank = threads_;
  f.exchange_every_ms = config_.mpi.exchange_every_ms;
  std::lock_guard<std::mutex> lock(mu_);
  const double session_s = std::max(1e-9, state_.Elapsed() - session_start_);
  for (int r = 0; r < world_.size; ++r) {
    const Peer& p = peers_[static_cast<size_t>(r)];
    f.rank_steps_per_s.push_back(
        r == 0 ? static_cast<double>(state_.server.global_steps() - steps_start_ - foreign_steps_) / session_s
               : p.steps_per_s);
    f.rank_bytes_per_s.push_back(static_cast<double>(p.bytes) / session_s);
    f.rank_comm_cpu_share.push_back(r == 0 ? comm_cpu_share_ : p.comm_cpu_share);
    f.rank_exchange_ms.push_back(p.exchange_ms);
    f.exchanges += p.exchanges;
    f.bytes_exchanged += p.bytes;
  }
  f.cross_rank_staleness_mean = NAN;
  if (!staleness_.empty()) {
    double sum = 0;
    for (int64_t s : staleness_) sum += static_cast<double>(s);
    f.cross_rank_staleness_mean = sum / static_cast<double>(staleness_.size());
    f.cross_rank_staleness_max = static_cast<double>(*std::max_element(staleness_.begin(), staleness_.end()));
  }
  f.cross_rank_staleness_p95 = Quantile(staleness_, 0.95);
  return f;
}

}  // namespace asyncrl::runtime
