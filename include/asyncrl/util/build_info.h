// Provenance: which build of asyncrl, on which machine. Recorded in checkpoint headers,
// summary.json and report.md, so a result can be traced to the code, compiler, flags and
// CPU that produced it (exact resume is only promised on the same build and CPU).
#pragma once

#include <string>

namespace asyncrl {

struct Provenance {
  std::string version;         // "0.1.0" (project version); empty: not recorded
  std::string git_commit;      // 40 hex digits; "unknown" outside a git checkout
  bool git_dirty = false;      // tracked files differed from the commit at build time
  std::string compiler;        // "GNU 12.2.0"
  std::string compiler_flags;  // what our targets compile with, e.g. "-O3 ... -march=native"
  std::string cpu_model;       // /proc/cpuinfo "model name"; "unknown" where absent
  int nproc = 0;               // cores this process may run on (affinity mask)

  bool operator==(const Provenance&) const = default;
};

// This binary on this machine (computed once; thread-safe).
const Provenance& ThisBuild();

// One line saying how the build or CPU of `then` (e.g. a checkpoint's) differs from `now`,
// or "" when both are the same build (version, commit, clean tree, compiler, flags) on the
// same CPU model. The core count is not compared: it does not change what a thread computes.
// A `then` that records no build (an older checkpoint) gives a line saying so.
//   "another build or CPU than the checkpoint's: commit 1a2b3c4d -> 5e6f7a8b (dirty); CPU
//    'Intel Xeon A' -> 'AMD EPYC B' (exactness is only promised on the same build)"
std::string DescribeProvenanceChange(const Provenance& then, const Provenance& now);

}  // namespace asyncrl
