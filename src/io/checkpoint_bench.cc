#include "asyncrl/io/checkpoint_bench.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <vector>

#include "asyncrl/io/checkpoint.h"
#include "asyncrl/util/build_info.h"
#include "asyncrl/util/error.h"

namespace fs = std::filesystem;

namespace asyncrl::io {
namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

void RunCheckpointCompressionBenchmark(std::ostream& out, const std::string& checkpoint_path,
                                       const std::string& out_dir) {
  const Checkpoint original = ReadCheckpointFile(checkpoint_path);
  uint64_t raw = 0, worker_raw = 0;
  for (const auto& [name, bytes] : original.sections) {
    raw += bytes.size();
    if (name.rfind("worker/", 0) == 0) worker_raw += bytes.size();
  }
  const fs::path dir =
      out_dir.empty() ? fs::path(checkpoint_path).parent_path() / "bench-compression" : fs::path(out_dir);
  const int cores = std::max(1, ThisBuild().nproc);
  char line[512];
  std::snprintf(line, sizeof line,
                "checkpoint %s: %s on %s, %zu sections, %.1f MB (worker sections %.1f MB); %d cores\n\n",
                checkpoint_path.c_str(), original.header.algo.c_str(), original.header.env_id.c_str(),
                original.sections.size(), raw / 1e6, worker_raw / 1e6, cores);
  out << line;
  out << "| compression | level | threads | on disk MB | ratio | compress s | write s (all) | read s (all) |\n"
         "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  struct Case {
    std::string compression;
    int level;
    int threads;
  };
  std::vector<Case> cases = {{"none", 0, 1}, {"auto", 1, 1}, {"auto", 3, 1}, {"zlib", 1, 1}, {"zlib", 6, 1}};
  if (cores > 1) cases.insert(cases.begin() + 3, {{"auto", 1, cores}, {"auto", 3, cores}});
  for (const Case& k : cases) {
    CheckpointWriteOptions o;
    o.compression = k.compression;
    o.level = k.level;
    o.threads = k.threads;
    // compression alone (the encoder), then the whole write as the trainer does it
    auto t0 = std::chrono::steady_clock::now();
    const size_t encoded = k.compression == "none" ? 0 : EncodeCheckpoint(original, o).size();
    const double compress_s = k.compression == "none" ? 0.0 : Seconds(t0);
    fs::remove_all(dir);
    t0 = std::chrono::steady_clock::now();
    const std::string path = WriteCheckpointFile(dir.string(), original, 1, o);
    const double write_s = Seconds(t0);
    const uint64_t on_disk = fs::file_size(path);
    if (encoded != 0 && encoded != on_disk) throw InternalError("bench: encoded and written sizes differ");
    t0 = std::chrono::steady_clock::now();
    const Checkpoint back = ReadCheckpointFile(path);
    const double read_s = Seconds(t0);
    if (back.sections != original.sections) throw InternalError("bench: the sections did not read back the same");
    std::snprintf(line, sizeof line, "| %s | %d | %d | %.1f | %.2f | %.2f | %.2f | %.2f |\n",
                  k.compression == "auto" ? "auto (zstd)" : k.compression.c_str(), k.level, k.threads, on_disk / 1e6,
                  static_cast<double>(raw) / static_cast<double>(on_disk), compress_s, write_s, read_s);
    out << line << std::flush;
  }
  fs::remove_all(dir);
}

}  // namespace asyncrl::io
