#include "asyncrl/optim/param_server.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>

#include "asyncrl/util/aligned.h"
#include "asyncrl/util/error.h"

// The Hogwild kernels race by design (see param_server.h); this is the one place they
// are kept out of ThreadSanitizer's view.
#if defined(__SANITIZE_THREAD__) || defined(ASYNCRL_SANITIZE_thread)
#define ASYNCRL_RACY_BY_DESIGN __attribute__((no_sanitize_thread, noinline))
#else
#define ASYNCRL_RACY_BY_DESIGN
#endif

namespace asyncrl::optim {

const char* KernelName(ApplyKernel kernel) {
  return kernel == ApplyKernel::kVectorised ? "vectorised (racy by design)" : "atomic_ref<float> relaxed";
}

namespace {
// One shared-RMSProp pass over [0, n). kPrefetch: with several workers the lines of p and g
// were last written by another core, and reading them first, writing after, costs two trips
// per line (fetch shared, then take ownership); a prefetch with intent to write, kAhead lines
// ahead, asks for ownership in one trip and keeps several in flight (docs/BENCHMARKS.md,
// "What two workers share"; `asyncrl bench apply` measures both).
template <bool kPrefetch>
ASYNCRL_RACY_BY_DESIGN inline void ApplyPass(float* params, float* square_avg, const float* grad, size_t n, float lr,
                                             float decay, float eps) {
  const float one_minus = 1.0f - decay;
  // no aliasing among the three arrays: the compiler vectorises the inner loops
  float* __restrict p = params;
  float* __restrict g = square_avg;
  const float* __restrict d = grad;
  constexpr size_t kLine = 64 / sizeof(float);
  constexpr size_t kAhead = 8 * kLine;
  if constexpr (kPrefetch) {
    for (size_t i = 0; i < std::min(n, kAhead); i += kLine) {
      __builtin_prefetch(p + i, 1, 3);
      __builtin_prefetch(g + i, 1, 3);
    }
  }
  size_t i = 0;
  for (; i + kLine <= n; i += kLine) {
    if constexpr (kPrefetch) {
      __builtin_prefetch(p + i + kAhead, 1, 3);  // past the end is harmless: a prefetch never faults
      __builtin_prefetch(g + i + kAhead, 1, 3);
    }
#pragma GCC ivdep
    for (size_t j = i; j < i + kLine; ++j) {
      const float gj = decay * g[j] + one_minus * d[j] * d[j];
      g[j] = gj;
      p[j] -= lr * d[j] / std::sqrt(gj + eps);
    }
  }
  for (; i < n; ++i) {
    const float gi = decay * g[i] + one_minus * d[i] * d[i];
    g[i] = gi;
    p[i] -= lr * d[i] / std::sqrt(gi + eps);
  }
}
}  // namespace

ASYNCRL_RACY_BY_DESIGN
void ApplyRacy(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay,
               float eps) {
  ApplyPass<true>(params, square_avg, grad, n, lr, decay, eps);
}

ASYNCRL_RACY_BY_DESIGN
void ApplyRacyNoPrefetch(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay,
                         float eps) {
  ApplyPass<false>(params, square_avg, grad, n, lr, decay, eps);
}

void ApplyAtomicRef(float* params, float* square_avg, const float* grad, size_t n, float lr, float decay,
                    float eps) {
  const float one_minus = 1.0f - decay;
  for (size_t i = 0; i < n; ++i) {
    std::atomic_ref<float> g(square_avg[i]);
    std::atomic_ref<float> p(params[i]);
    const float gi = decay * g.load(std::memory_order_relaxed) + one_minus * grad[i] * grad[i];
    g.store(gi, std::memory_order_relaxed);
    p.store(p.load(std::memory_order_relaxed) - lr * grad[i] / std::sqrt(gi + eps), std::memory_order_relaxed);
  }
}

ASYNCRL_RACY_BY_DESIGN
void CopyRacy(float* dst, const float* src, size_t n) {
  float* __restrict o = dst;
  const float* __restrict s = src;
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) o[i] = s[i];
}

ASYNCRL_RACY_BY_DESIGN
void AverageRacy(float* avg, const float* src, size_t n, float alpha) {
  const float beta = 1.0f - alpha;
  float* __restrict a = avg;
  const float* __restrict s = src;
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) a[i] = alpha * a[i] + beta * s[i];
}

ASYNCRL_RACY_BY_DESIGN
void AddRacy(float* dst, const float* delta, size_t n) {
  float* __restrict o = dst;
  const float* __restrict d = delta;
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) o[i] += d[i];
}

ASYNCRL_RACY_BY_DESIGN
void DeltaRacy(float* delta, const float* now, const float* base, size_t n) {
  float* __restrict o = delta;
  const float* __restrict a = now;
  const float* __restrict b = base;
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) o[i] = a[i] - b[i];
}

ASYNCRL_RACY_BY_DESIGN
void RebaseRacy(float* local, const float* pulled, const float* snapshot, size_t n) {
  float* __restrict o = local;
  const float* __restrict g = pulled;
  const float* __restrict s = snapshot;
#pragma GCC ivdep
  for (size_t i = 0; i < n; ++i) o[i] = g[i] + (o[i] - s[i]);
}

namespace {
float* AllocateOrThrow(size_t n) { return MakeAlignedFloats(n).release(); }
}  // namespace

ParamServer::ParamServer(size_t num_params, RmsPropOptions options, ApplyKernel kernel)
    : size_(num_params), options_(options), kernel_(kernel) {
  ASYNCRL_CHECK(num_params > 0, "empty parameter vector");
  params_ = AllocateOrThrow(size_);
  square_avg_ = AllocateOrThrow(size_);
}

ParamServer::~ParamServer() {
  AlignedFree{}(params_);
  AlignedFree{}(square_avg_);
  AlignedFree{}(aux_);
}

void ParamServer::EnableAux(const AuxOptions& options) {
  ASYNCRL_CHECK(aux_ == nullptr, "auxiliary vector enabled twice");
  if (!options.enabled()) return;
  ASYNCRL_CHECK(options.kind != AuxOptions::Kind::kPeriodicCopy || options.period > 0, "aux period must be > 0");
  ASYNCRL_CHECK(options.kind != AuxOptions::Kind::kAverage || (options.alpha >= 0.0 && options.alpha <= 1.0),
                "aux alpha must be in [0, 1]");
  aux_options_ = options;
  aux_ = AllocateOrThrow(size_);
  std::memcpy(aux_, params_, size_ * sizeof(float));
}

void ParamServer::SyncAux(float* dst) const {
  ASYNCRL_CHECK(aux_ != nullptr, "SyncAux without an auxiliary vector");
  CopyRacy(dst, aux_, size_);
}

void ParamServer::UpdateAux(int64_t steps_before, int64_t steps_after) {
  switch (aux_options_.kind) {
    case AuxOptions::Kind::kNone: return;
    case AuxOptions::Kind::kAverage:
      AverageRacy(aux_, params_, size_, static_cast<float>(aux_options_.alpha));
      return;
    case AuxOptions::Kind::kPeriodicCopy:
      CopyIfPeriodPassed(steps_before, steps_after);
      return;
  }
}

void ParamServer::CopyIfPeriodPassed(int64_t steps_before, int64_t steps_after) {
  if (aux_external_) return;
  if (steps_after / aux_options_.period > steps_before / aux_options_.period) {
    CopyRacy(aux_, params_, size_);
    aux_copies_.fetch_add(1, std::memory_order_relaxed);
  }
}

void ParamServer::Initialise(const float* params) {
  std::memcpy(params_, params, size_ * sizeof(float));
  std::memset(square_avg_, 0, size_ * sizeof(float));
  if (aux_ != nullptr) std::memcpy(aux_, params_, size_ * sizeof(float));
}

void ParamServer::Sync(float* dst) const {
  if (kernel_ == ApplyKernel::kVectorised) {
    CopyRacy(dst, params_, size_);
  } else {
    for (size_t i = 0; i < size_; ++i) dst[i] = std::atomic_ref<float>(params_[i]).load(std::memory_order_relaxed);
  }
}

void ParamServer::Apply(const float* grad, float lr) {
  if (kernel_ == ApplyKernel::kVectorised) {
    ApplyRacy(params_, square_avg_, grad, size_, lr, options_.decay, options_.eps);
  } else {
    ApplyAtomicRef(params_, square_avg_, grad, size_, lr, options_.decay, options_.eps);
  }
}

LrSchedule::LrSchedule(Kind kind, double lr, int64_t horizon, int64_t warmup)
    : kind_(kind), lr_(lr), horizon_(horizon), warmup_(warmup) {
  if (warmup_ < 0) throw InputError(Format("optim.lr_warmup_steps = ", warmup_, " must be >= 0"));
  if (kind_ == Kind::kLinear && horizon_ <= 0) {
    throw InputError(Format("optim.lr_schedule: linear needs a horizon > 0 (optim.lr_anneal_steps or runtime.max_steps), got ",
                            horizon_));
  }
}

LrSchedule::Kind LrSchedule::Parse(const std::string& name) {
  if (name == "constant") return Kind::kConstant;
  if (name == "linear") return Kind::kLinear;
  throw InputError("optim.lr_schedule: '" + name + "' is not one of constant, linear");
}

float LrSchedule::At(int64_t t) const {
  double lr = lr_;
  if (kind_ == Kind::kLinear) lr *= std::max(0.0, 1.0 - static_cast<double>(t) / static_cast<double>(horizon_));
  if (t < warmup_) lr *= static_cast<double>(std::max<int64_t>(t, 0)) / static_cast<double>(warmup_);
  return static_cast<float>(lr);
}

float ClipByGlobalNorm(float* grad, size_t n, float max_norm) {
  // Eight independent accumulators: a single chain of dependent double adds waits one add
  // latency per element; eight chains can be vectorised. The summation order is fixed, so
  // the result is reproducible.
  constexpr size_t kLanes = 8;
  double acc[kLanes] = {};
  size_t i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (size_t l = 0; l < kLanes; ++l) acc[l] += static_cast<double>(grad[i + l]) * grad[i + l];
  }
  for (size_t l = 0; i < n; ++i, ++l) acc[l] += static_cast<double>(grad[i]) * grad[i];
  double sq = 0.0;
  for (double a : acc) sq += a;
  const float norm = static_cast<float>(std::sqrt(sq));
  if (max_norm > 0.0f && std::isfinite(norm) && norm > max_norm) {
    const float scale = max_norm / norm;
    for (size_t i = 0; i < n; ++i) grad[i] *= scale;
  }
  return norm;
}

}  // namespace asyncrl::optim
