// Checkpoint files (docs/CHECKPOINT.md has the byte layout).
//
//   magic "ASYNCRL\x1a" | u32 format version | u32 section count |
//   sections: { str name | u8 codec | u64 stored length | u64 raw length |
//               u32 CRC-32 of the stored bytes | stored bytes }...
//
// The first section is always "header" (the resolved config, algorithm, env id, model
// signature, counters, the provenance of the build that wrote it), stored raw. Other
// sections may be stored compressed (zstd or zlib; checkpoint.compression): the reader
// hands them out decompressed. It trusts no length: every size is checked against what is
// left of the file, and every raw length against what its stored bytes can decode to,
// before anything is allocated; every CRC is verified, and any problem is an InputError
// naming the file and the reason. Format 1 (no codec, no raw length, no provenance) still
// loads.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "asyncrl/util/build_info.h"
#include "asyncrl/util/compress.h"

namespace asyncrl::io {

// 2: per-section codec and raw length, provenance in the header. 1: the first layout.
inline constexpr uint32_t kCheckpointFormat = 2;

struct CheckpointHeader {
  std::string config_yaml;  // the resolved config of the run
  std::string algo;
  std::string env_id;
  std::string model_signature;
  uint64_t num_params = 0;
  int64_t global_steps = 0;
  int64_t updates = 0;
  int64_t episodes = 0;
  double wall_s = 0.0;       // wall seconds of the run so far (all sessions)
  int32_t threads = 0;       // workers whose state is saved
  int64_t metrics_rows = 0;  // rows of metrics.csv / episodes.csv (header excluded)
  int64_t episode_rows = 0;  // written when the snapshot was taken
  // the build and machine that wrote the checkpoint: this one for a new checkpoint; read
  // from a format-1 file: empty (not recorded)
  Provenance provenance = ThisBuild();
};

// How a section was stored in the file it was read from.
struct SectionStorage {
  Codec codec = Codec::kRaw;
  uint64_t stored_bytes = 0;  // on disk (the CRC covers these)
};

struct Checkpoint {
  CheckpointHeader header;
  // named sections after the header, in file order
  std::vector<std::pair<std::string, std::vector<uint8_t>>> sections;
  // filled by DecodeCheckpoint: the file's format and, parallel to sections, how each was
  // stored; ignored by the writers
  uint32_t format = kCheckpointFormat;
  std::vector<SectionStorage> storage;

  // The payload of a section; throws InputError naming `what` when it is missing.
  const std::vector<uint8_t>& Section(const std::string& name, const std::string& what) const;
  bool Has(const std::string& name) const;
};

// How a checkpoint is written.
struct CheckpointWriteOptions {
  // checkpoint.compression: "auto" (default): the worker/<i> sections (which hold the ACER
  // and DQN replays) with zstd, the others raw; "zstd" or "zlib": every section but the
  // header with that codec; "none": all raw. A section that does not get smaller is stored
  // raw whatever the choice.
  std::string compression = "auto";
  // threads compressing a section; 0: the cores this process may use
  int threads = 0;
  // the codec's level; 0: DefaultLevel (util/compress.h)
  int level = 0;
  // 1 writes the first layout (no provenance, nothing compressed): for tests and tools
  uint32_t format = kCheckpointFormat;
};

// The values checkpoint.compression accepts, in the order docs list them.
const std::vector<std::string>& CheckpointCompressionChoices();

std::vector<uint8_t> EncodeCheckpoint(const Checkpoint& checkpoint, const CheckpointWriteOptions& options = {});
// Throws InputError "<what>: <reason>" for anything but a valid checkpoint.
Checkpoint DecodeCheckpoint(std::span<const uint8_t> bytes, const std::string& what);

// Reads and decodes a file (its size checked before reading).
Checkpoint ReadCheckpointFile(const std::string& path);

// Writes ckpt-<global_steps>.bin atomically into dir (created if missing), then the
// `latest` file naming it, then removes all but the newest `keep`. Returns the path. The
// bytes are EncodeCheckpoint's with the same options; sections are compressed here (call
// it after the workers are released), each on options.threads threads.
// Any failure throws IoError naming the file that failed (the checkpoint or `latest`);
// then no file is left under the new checkpoint's name and `latest` still names the
// previous checkpoint, which is untouched.
std::string WriteCheckpointFile(const std::string& dir, const Checkpoint& checkpoint, int keep,
                                const CheckpointWriteOptions& options = {});

// The checkpoint files of dir, newest (most steps) first.
std::vector<std::string> ListCheckpoints(const std::string& dir);

// Loads the newest valid checkpoint of dir: the one `latest` names, else the others by
// steps. Each damaged one is reported as a line in *skipped. Throws InputError when none
// is valid (or dir has none).
Checkpoint LoadNewestCheckpoint(const std::string& dir, std::string* loaded_path, std::vector<std::string>* skipped);

}  // namespace asyncrl::io
