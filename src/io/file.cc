#include "asyncrl/io/file.h"

#include <fcntl.h>
#include <fnmatch.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>

#include "asyncrl/util/error.h"

namespace fs = std::filesystem;

namespace asyncrl::io {

void ThrowIoError(const std::string& path, int error_number, const std::string& verb, const std::string& detail) {
  std::string what = "cannot " + verb + " '" + path + "': " + std::strerror(error_number);
  if (!detail.empty()) what += " (" + detail + ")";
  throw IoError(what, path, error_number);
}

namespace {

fs::path FolderOf(const std::string& path) {
  const fs::path target(path);
  return target.has_parent_path() ? target.parent_path() : fs::path(".");
}

// All bytes or an errno: write(2) may write less than asked (a full disk mid-way, a
// signal), so it loops until done or an error.
int WriteAll(int fd, const uint8_t* data, size_t size) {
  size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, data + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;  // write(2) makes no progress only on a broken file
    done += static_cast<size_t>(n);
  }
  return 0;
}

// After a rename, so the new directory entry survives a power cut. Its failure is not
// reported: the file is in place by then, and some filesystems cannot fsync a folder.
void SyncFolder(const fs::path& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

}  // namespace

void WriteFileAtomic(const std::string& path, std::span<const std::span<const uint8_t>> parts) {
  const fs::path dir = FolderOf(path);
  std::string tmp_name = ".";
  tmp_name += fs::path(path).filename().string();
  tmp_name += ".tmp";
  const std::string tmp = (dir / tmp_name).string();
  int fd = -1;
  // every failure: the temporary goes, the target stays as it was
  const auto fail = [&](int error_number) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    ThrowIoError(path, error_number);
  };
  if (const int e = fault::Check(path, fault::Op::kOpen)) ThrowIoError(path, e);
  fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowIoError(path, errno);
  if (const int e = fault::Check(path, fault::Op::kWrite)) fail(e);
  for (const std::span<const uint8_t> content : parts) {
    if (const int e = WriteAll(fd, content.data(), content.size())) fail(e);
  }
  if (const int e = fault::Check(path, fault::Op::kSync)) fail(e);
  if (::fsync(fd) != 0) fail(errno);
  if (const int e = fault::Check(path, fault::Op::kClose)) fail(e);
  const int closed = ::close(fd);
  fd = -1;  // released even when close reports an error
  if (closed != 0) fail(errno);
  if (const int e = fault::Check(path, fault::Op::kRename)) fail(e);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(errno);
  SyncFolder(dir);
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::span<const uint8_t> part(reinterpret_cast<const uint8_t*>(content.data()), content.size());
  WriteFileAtomic(path, std::span<const std::span<const uint8_t>>(&part, 1));
}

void CommitFile(const std::string& temp_path, const std::string& path) {
  int fd = -1;
  const auto fail = [&](int error_number) {
    if (fd >= 0) ::close(fd);
    ::unlink(temp_path.c_str());
    ThrowIoError(path, error_number);
  };
  if (const int e = fault::Check(path, fault::Op::kWrite)) fail(e);
  fd = ::open(temp_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(errno);
  if (const int e = fault::Check(path, fault::Op::kSync)) fail(e);
  if (::fsync(fd) != 0) fail(errno);
  ::close(fd);  // read-only: nothing left to lose
  fd = -1;
  if (const int e = fault::Check(path, fault::Op::kRename)) fail(e);
  if (::rename(temp_path.c_str(), path.c_str()) != 0) fail(errno);
  SyncFolder(FolderOf(path));
}

int ProbeWritableDir(const std::string& dir) {
  const std::string probe = (fs::path(dir) / (".asyncrl-probe-" + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  ::close(fd);
  ::unlink(probe.c_str());
  return 0;
}

OutFile::OutFile(const std::string& path, Mode mode) : path_(path) {
  if (const int e = fault::Check(path_, fault::Op::kOpen)) ThrowIoError(path_, e);
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (mode == Mode::kAppend ? O_APPEND : O_TRUNC);
  fd_ = ::open(path_.c_str(), flags, 0644);
  if (fd_ < 0) ThrowIoError(path_, errno);
}

OutFile::~OutFile() {
  if (fd_ >= 0) ::close(fd_);
}

OutFile::OutFile(OutFile&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) { other.fd_ = -1; }

OutFile& OutFile::operator=(OutFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void OutFile::Write(std::string_view bytes) {
  ASYNCRL_CHECK(fd_ >= 0, "write to closed file ", path_);
  if (bytes.empty()) return;
  if (const int e = fault::Check(path_, fault::Op::kWrite)) ThrowIoError(path_, e);
  if (const int e = WriteAll(fd_, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size())) {
    ThrowIoError(path_, e);
  }
}

void OutFile::Sync() {
  ASYNCRL_CHECK(fd_ >= 0, "sync of closed file ", path_);
  if (const int e = fault::Check(path_, fault::Op::kSync)) ThrowIoError(path_, e);
  if (::fsync(fd_) != 0) ThrowIoError(path_, errno);
}

void OutFile::Close() {
  if (fd_ < 0) return;
  const int injected = fault::Check(path_, fault::Op::kClose);
  const int closed = ::close(fd_);
  const int error_number = errno;
  fd_ = -1;
  if (injected != 0) ThrowIoError(path_, injected);
  if (closed != 0) ThrowIoError(path_, error_number);
}

namespace fault {
namespace {

enum State : int { kUnread, kOff, kOn };

struct ActiveRule {
  Rule rule;
  int64_t seen = 0;  // stages of matching files counted so far
};

std::atomic<int> g_state{kUnread};  // kOff: the only thing a write reads
std::mutex g_mutex;
std::vector<ActiveRule> g_rules;  // guarded by g_mutex

// with g_mutex held
void Install(const std::vector<Rule>& rules) {
  g_rules.clear();
  for (const Rule& r : rules) g_rules.push_back({r, 0});
  g_state.store(g_rules.empty() ? kOff : kOn, std::memory_order_release);
}

// with g_mutex held
void ReadEnvironmentLocked() {
  if (g_state.load(std::memory_order_relaxed) != kUnread) return;
  const char* spec = std::getenv("ASYNCRL_FAULT");
  if (spec == nullptr || *spec == '\0') {
    Install({});
    return;
  }
  try {
    Install(Parse(spec));
  } catch (...) {
    Install({});  // reported once, by whoever read it first
    throw;
  }
}

struct ErrnoName {
  const char* name;
  int value;
};
constexpr ErrnoName kErrnoNames[] = {{"ENOSPC", ENOSPC}, {"EFBIG", EFBIG},   {"EIO", EIO},     {"EACCES", EACCES},
                                     {"EROFS", EROFS},   {"EDQUOT", EDQUOT}, {"EPERM", EPERM}, {"EBADF", EBADF}};

std::vector<std::string> SplitOn(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == sep)
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

bool ParseInt(const std::string& s, int64_t* out) {
  if (s.empty() || s.size() > 18 || s.find_first_not_of("0123456789") != std::string::npos) return false;
  *out = std::stoll(s);
  return true;
}

}  // namespace

std::vector<Rule> Parse(const std::string& spec) {
  const std::string grammar = "; expected GLOB:ERRNO[:after=N][:op=open|write|sync|close|rename], rules split by ','";
  std::vector<Rule> rules;
  for (const std::string& text : SplitOn(spec, ',')) {
    const std::string what = "ASYNCRL_FAULT: rule '" + text + "'";
    const std::vector<std::string> parts = SplitOn(text, ':');
    if (parts.size() < 2 || parts[0].empty()) throw InputError(what + ": no GLOB:ERRNO" + grammar);
    Rule rule;
    rule.path_glob = parts[0];
    for (const ErrnoName& e : kErrnoNames) {
      if (parts[1] == e.name) rule.error = e.value;
    }
    int64_t number = 0;
    if (rule.error == 0 && ParseInt(parts[1], &number) && number > 0 && number < 4096) {
      rule.error = static_cast<int>(number);
    }
    if (rule.error == 0) {
      throw InputError(what + ": unknown errno '" + parts[1] +
                       "' (ENOSPC, EFBIG, EIO, EACCES, EROFS, EDQUOT, EPERM, EBADF or a number)");
    }
    for (size_t i = 2; i < parts.size(); ++i) {
      const std::string& p = parts[i];
      if (p.rfind("after=", 0) == 0) {
        if (!ParseInt(p.substr(6), &rule.after))
          throw InputError(what + ": after= takes a count >= 0, got '" + p + "'");
      } else if (p.rfind("op=", 0) == 0) {
        const std::string op = p.substr(3);
        if (op == "open")
          rule.op = Op::kOpen;
        else if (op == "write")
          rule.op = Op::kWrite;
        else if (op == "sync")
          rule.op = Op::kSync;
        else if (op == "close")
          rule.op = Op::kClose;
        else if (op == "rename")
          rule.op = Op::kRename;
        else
          throw InputError(what + ": unknown op '" + op + "' (open, write, sync, close or rename)");
      } else {
        throw InputError(what + ": unknown field '" + p + "'" + grammar);
      }
    }
    rules.push_back(rule);
  }
  return rules;
}

void Set(const Rule& rule) { Set(std::vector<Rule>{rule}); }

void Set(const std::vector<Rule>& rules) {
  for (const Rule& r : rules) ASYNCRL_CHECK(r.error > 0 && r.after >= 0, "fault rule for ", r.path_glob);
  const std::lock_guard<std::mutex> lock(g_mutex);
  Install(rules);
}

void Clear() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  Install({});
}

void LoadFromEnvironment() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  ReadEnvironmentLocked();
}

void ReloadFromEnvironment() {
  const std::lock_guard<std::mutex> lock(g_mutex);
  g_state.store(kUnread, std::memory_order_relaxed);
  ReadEnvironmentLocked();
}

int Check(const std::string& path, Op op) {
  if (g_state.load(std::memory_order_relaxed) == kOff) [[likely]] {
    return 0;
  }
  const std::lock_guard<std::mutex> lock(g_mutex);
  ReadEnvironmentLocked();
  if (g_rules.empty()) return 0;
  const size_t slash = path.find_last_of('/');
  const std::string base = slash == std::string::npos ? path : path.substr(slash + 1);
  int error_number = 0;
  for (ActiveRule& r : g_rules) {
    if (r.rule.op != op || ::fnmatch(r.rule.path_glob.c_str(), base.c_str(), 0) != 0) continue;
    ++r.seen;
    if (r.seen > r.rule.after && error_number == 0) error_number = r.rule.error;
  }
  return error_number;
}

}  // namespace fault
}  // namespace asyncrl::io
