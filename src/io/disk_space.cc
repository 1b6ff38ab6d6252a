#include "asyncrl/io/disk_space.h"

#include <sys/statvfs.h>

#include <cstdio>
#include <cstdlib>
#include <string>

namespace asyncrl::io {

int64_t FreeBytes(const std::string& path) {
  if (const char* fake = std::getenv("ASYNCRL_FREE_BYTES"); fake != nullptr && *fake != '\0') {
    char* end = nullptr;
    const long long v = std::strtoll(fake, &end, 10);
    if (end != fake && *end == '\0' && v >= 0) return v;
  }
  struct statvfs s {};
  if (::statvfs(path.c_str(), &s) != 0) return -1;
  return static_cast<int64_t>(s.f_bavail) * static_cast<int64_t>(s.f_frsize);
}

std::string HumanBytes(double bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB", "PB"};
  int u = 0;
  while (bytes >= 999.5 && u < 5) {
    bytes /= 1000.0;
    ++u;
  }
  char buf[32];
  if (u == 0) {
    std::snprintf(buf, sizeof buf, "%.0f B", bytes);
  } else {
    std::snprintf(buf, sizeof buf, bytes < 9.995 ? "%.2f %s" : bytes < 99.95 ? "%.1f %s" : "%.0f %s", bytes, units[u]);
  }
  return buf;
}

}  // namespace asyncrl::io
