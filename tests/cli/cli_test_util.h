// What the CLI tests share: a command's outcome, reading a file back, and a scratch folder
// per test file (named by its prefix, unique to this process).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace asyncrl::cli_test {

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// TEMP/<prefix>-<pid>, emptied and created; call it once per test file (from a static)
inline std::filesystem::path MakeScratch(const std::string& prefix) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / (prefix + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace asyncrl::cli_test
