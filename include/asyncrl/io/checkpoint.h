// Checkpoint files (docs/CHECKPOINT.md has the byte layout).
//
//   magic "ASYNCRL\x1a" | u32 format version | u32 section count |
//   sections: { str name | u64 payload length | u32 CRC-32 of payload | payload }...
//
// The first section is always "header" (the resolved config, algorithm, env id, model
// signature, counters). The reader trusts no length: every size is checked against what
// is left of the file before anything is allocated, every CRC is verified, and any
// problem is an InputError naming the file and the reason.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace asyncrl::io {

inline constexpr uint32_t kCheckpointFormat = 1;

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
};

struct Checkpoint {
  CheckpointHeader header;
  // named sections after the header, in file order
  std::vector<std::pair<std::string, std::vector<uint8_t>>> sections;

  // The payload of a section; throws InputError naming `what` when it is missing.
  const std::vector<uint8_t>& Section(const std::string& name, const std::string& what) const;
  bool Has(const std::string& name) const;
};

std::vector<uint8_t> EncodeCheckpoint(const Checkpoint& checkpoint);
// Throws InputError "<what>: <reason>" for anything but a valid checkpoint.
Checkpoint DecodeCheckpoint(std::span<const uint8_t> bytes, const std::string& what);

// Reads and decodes a file (its size checked before reading).
Checkpoint ReadCheckpointFile(const std::string& path);

// Writes ckpt-<global_steps>.bin atomically into dir (created if missing), then the
// `latest` file naming it, then removes all but the newest `keep`. Returns the path.
// Any failure throws IoError naming the file that failed (the checkpoint or `latest`);
// then no file is left under the new checkpoint's name and `latest` still names the
// previous checkpoint, which is untouched.
std::string WriteCheckpointFile(const std::string& dir, const Checkpoint& checkpoint, int keep);

// The checkpoint files of dir, newest (most steps) first.
std::vector<std::string> ListCheckpoints(const std::string& dir);

// Loads the newest valid checkpoint of dir: the one `latest` names, else the others by
// steps. Each damaged one is reported as a line in *skipped. Throws InputError when none
// is valid (or dir has none).
Checkpoint LoadNewestCheckpoint(const std::string& dir, std::string* loaded_path, std::vector<std::string>* skipped);

}  // namespace asyncrl::io
