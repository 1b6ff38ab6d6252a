// Free space of the file system a run writes to, for the checks before each checkpoint.
#pragma once

#include <cstdint>
#include <string>

namespace asyncrl::io {

// Bytes an unprivileged process may still write on the file system holding path (statvfs
// f_bavail * f_frsize); -1 when it cannot be told. The environment variable
// ASYNCRL_FREE_BYTES, when set to a number, is returned instead: the seam the free-space
// tests use (a full disk cannot be made on every machine).
int64_t FreeBytes(const std::string& path);

// "5.4 GB", "812 kB", "97 B": decimal units, three significant digits.
std::string HumanBytes(double bytes);

}  // namespace asyncrl::io
