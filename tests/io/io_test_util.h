// Helpers of the io tests: scratch folders, folder listings, and a forked child process
// under resource limits (RLIMIT_FSIZE with SIGXFSZ ignored: real EFBIG; RLIMIT_AS: a
// memory bound).
#pragma once

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "asyncrl/io/file.h"

namespace asyncrl::io::testing {

namespace fs = std::filesystem;

inline fs::path ScratchDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("asyncrl-io-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// the file names in dir, sorted
inline std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

inline std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "cannot write 'PATH': <strerror>": the one line every failed write is
inline std::string WriteError(const std::string& path, int error_number) {
  return "cannot write '" + path + "': " + std::strerror(error_number);
}

inline std::string OpName(fault::Op op) {
  switch (op) {
    case fault::Op::kOpen:
      return "open";
    case fault::Op::kWrite:
      return "write";
    case fault::Op::kSync:
      return "sync";
    case fault::Op::kClose:
      return "close";
    case fault::Op::kRename:
      return "rename";
  }
  return "?";
}

inline long VmSizeBytes() {
  std::ifstream in("/proc/self/status");
  std::string key;
  long kib = 0;
  while (in >> key) {
    if (key == "VmSize:") {
      in >> kib;
      return kib * 1024;
    }
    in.ignore(1 << 16, '\n');
  }
  return 0;
}

struct ChildLimits {
  rlim_t file_size = RLIM_INFINITY;  // RLIMIT_FSIZE; SIGXFSZ is ignored, so writes past it fail with EFBIG
  long address_headroom = 0;         // > 0: RLIMIT_AS = the child's address space at fork + this
};

// Runs body in a forked child under the limits. Returns what body returned ("" for
// success), or the exception it threw, or how the child died.
inline std::string InChild(const ChildLimits& limits, const std::function<std::string()>& body) {
  int fds[2];
  if (::pipe(fds) != 0) return std::string("pipe: ") + std::strerror(errno);
  const pid_t pid = ::fork();
  if (pid < 0) return std::string("fork: ") + std::strerror(errno);
  if (pid == 0) {
    ::close(fds[0]);
    std::string message;
    try {
      ::signal(SIGXFSZ, SIG_IGN);
      if (limits.file_size != RLIM_INFINITY) {
        const rlimit r{limits.file_size, limits.file_size};
        if (::setrlimit(RLIMIT_FSIZE, &r) != 0) throw std::runtime_error("setrlimit(RLIMIT_FSIZE) failed");
      }
      if (limits.address_headroom > 0) {
        const rlim_t as = static_cast<rlim_t>(VmSizeBytes() + limits.address_headroom);
        const rlimit r{as, as};
        if (::setrlimit(RLIMIT_AS, &r) != 0) throw std::runtime_error("setrlimit(RLIMIT_AS) failed");
      }
      message = body();
    } catch (const std::exception& e) {
      message = std::string("threw: ") + e.what();
    } catch (...) {
      message = "threw something else";
    }
    size_t done = 0;
    while (done < message.size()) {
      const ssize_t n = ::write(fds[1], message.data() + done, message.size() - done);
      if (n <= 0) break;
      done += static_cast<size_t>(n);
    }
    ::_exit(message.empty() ? 0 : 1);
  }
  ::close(fds[1]);
  std::string message;
  char buf[4096];
  ssize_t n;
  while ((n = ::read(fds[0], buf, sizeof buf)) > 0) message.append(buf, static_cast<size_t>(n));
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (!WIFEXITED(status)) return message + " (child killed by signal " + std::to_string(WTERMSIG(status)) + ")";
  if (WEXITSTATUS(status) != 0 && message.empty()) return "child exited " + std::to_string(WEXITSTATUS(status));
  return message;
}

}  // namespace asyncrl::io::testing
