// The one layer that writes files: every byte asyncrl puts on disk (CSV logs, checkpoints
// and `latest`, summary.json, report.md, eval.json, scale.*, config.yaml, videos) goes
// through the functions here, so that
//   - every failure (open, write, short write, fsync, close, rename, ftruncate) is one
//     IoError whose what() is "cannot write 'FINAL_PATH': <strerror>", naming the file the
//     caller asked for, never a temporary name;
//   - a whole-file write is atomic: on failure the temporary is removed and the previous
//     content of the target is untouched;
//   - failures can be injected (io::fault below, or the ASYNCRL_FAULT environment
//     variable) to test every writer's failure path without filling a disk.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace asyncrl::io {

// Throws IoError("cannot <verb> 'path': strerror(error_number)" [+ " (detail)"]).
[[noreturn]] void ThrowIoError(const std::string& path, int error_number, const std::string& verb = "write",
                               const std::string& detail = "");

// Writes content to path via a temporary file beside it (".<name>.tmp"): open, write,
// fsync, close, rename, fsync the folder. Readers see the old file or the new one, never
// half of one. Throws IoError naming path; the temporary is gone and path is untouched.
void WriteFileAtomic(const std::string& path, const std::string& content);
// The same for content in pieces, written in order without joining them (a checkpoint's
// sections are written straight from where they are held, not copied into one buffer).
void WriteFileAtomic(const std::string& path, std::span<const std::span<const uint8_t>> parts);

// Moves a finished temporary file (written by someone else, e.g. a video encoder, in the
// same folder) onto path: fsync, rename, fsync the folder. One "write" of path for fault
// injection. On failure removes temp_path and throws IoError naming path.
void CommitFile(const std::string& temp_path, const std::string& path);

// 0 when a file can be created (and is then removed) in dir, else the errno. For input
// checks before a run or command starts, which report InputError themselves; not subject
// to fault injection.
int ProbeWritableDir(const std::string& dir);

// A file written in a stream of appends (the CSV logs), unbuffered: each Write is one
// write of the file for fault injection and reaches the kernel before it returns (a loop
// over short writes). Errors throw IoError naming path. Not thread-safe.
class OutFile {
 public:
  enum class Mode { kCreate, kAppend };  // kCreate truncates an existing file
  OutFile() = default;
  OutFile(const std::string& path, Mode mode);
  ~OutFile();  // closes, ignoring errors (call Close() to see them)
  OutFile(OutFile&& other) noexcept;
  OutFile& operator=(OutFile&& other) noexcept;
  OutFile(const OutFile&) = delete;
  OutFile& operator=(const OutFile&) = delete;

  void Write(std::string_view bytes);
  void Sync();   // fsync
  void Close();  // idempotent
  bool is_open() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

// Fault injection: make the layer's writes of chosen files fail with a chosen errno, as
// if the disk were full (ENOSPC), the file too large (EFBIG), the device broken (EIO).
//
// A rule matches a file by its final name's basename (fnmatch glob: "ckpt-*.bin",
// "metrics.csv", "*"), never by a temporary name, and fails one stage of an operation:
//   open    opening the file (or an atomic write's temporary)
//   write   putting data in it: one WriteFileAtomic, one OutFile::Write (a CsvWriter
//           flush), a TruncateCsv's ftruncate, a video's commit
//   sync    an fsync of it
//   close   closing it
//   rename  the rename of an atomic write or commit onto it
// The first `after` such stages on matching files succeed; every later one fails. The
// counter is per rule, over all files it matches ("*" counts every file's writes).
//
// The environment variable ASYNCRL_FAULT holds rules, read once at the first write (or
// by LoadFromEnvironment):
//   ASYNCRL_FAULT = RULE[,RULE...]
//   RULE          = GLOB:ERRNO[:after=N][:op=open|write|sync|close|rename]
//   ERRNO         = ENOSPC | EFBIG | EIO | EACCES | EROFS | EDQUOT | EPERM | EBADF | a number
// e.g. 'ckpt-*.bin:ENOSPC' (every checkpoint write fails), 'metrics.csv:EIO:after=3'
// (the 4th and later writes of metrics.csv fail), '*:EFBIG:after=100' (the 101st write of
// any file, and every one after it).
//
// When no rule is set the check is one relaxed atomic load.
namespace fault {

enum class Op { kOpen, kWrite, kSync, kClose, kRename };

struct Rule {
  std::string path_glob = "*";
  int error = 0;      // the errno to fail with (> 0)
  int64_t after = 0;  // this many matching stages succeed first
  Op op = Op::kWrite;
};

// Replaces every rule (the environment's included) by these.
void Set(const Rule& rule);
void Set(const std::vector<Rule>& rules);
// Removes every rule; the environment is not read afterwards.
void Clear();
// Parses ASYNCRL_FAULT's grammar; throws InputError naming the bad part.
std::vector<Rule> Parse(const std::string& spec);
// Reads ASYNCRL_FAULT now if it was not read yet (a bad value throws InputError, so a
// command can reject it before it starts). Idempotent.
void LoadFromEnvironment();
// Forgets every rule and reads ASYNCRL_FAULT again now (tests of the variable itself).
void ReloadFromEnvironment();

// For the layer: the errno to fail `op` of the file named `path` with, or 0. Counts the
// stage against every matching rule.
int Check(const std::string& path, Op op);

// Sets rules for a scope (tests), then clears them.
class Scoped {
 public:
  explicit Scoped(const Rule& rule) { Set(rule); }
  explicit Scoped(const std::vector<Rule>& rules) { Set(rules); }
  ~Scoped() { Clear(); }
  Scoped(const Scoped&) = delete;
  Scoped& operator=(const Scoped&) = delete;
};

}  // namespace fault
}  // namespace asyncrl::io
