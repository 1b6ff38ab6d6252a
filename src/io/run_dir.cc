#include "asyncrl/io/run_dir.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "asyncrl/util/error.h"

namespace fs = std::filesystem;

namespace asyncrl::io {

std::string DefaultRunDir(const std::string& config_path) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", &utc);
  return (fs::path("runs") / (fs::path(config_path).stem().string() + "-" + stamp)).string();
}

void CreateRunDir(const std::string& path) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    if (!fs::is_directory(path, ec)) throw InputError("run directory '" + path + "' exists and is not a directory");
    if (!fs::is_empty(path, ec)) {
      throw InputError("run directory '" + path +
                       "' already exists and is not empty; choose another --run-dir (or `asyncrl resume` it)");
    }
  } else if (!fs::create_directories(path, ec) || ec) {
    throw InputError("cannot create run directory '" + path + "': " + ec.message());
  }
  const std::string probe = (fs::path(path) / ".write-test").string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) {
    const std::string reason = std::strerror(errno);
    fs::remove(path, ec);  // only removes it if empty, i.e. if we made it
    throw InputError("run directory '" + path + "' is not writable: " + reason);
  }
  ::close(fd);
  fs::remove(probe, ec);
}

void WriteFileAtomic(const std::string& path, std::span<const std::span<const uint8_t>> parts) {
  const fs::path target(path);
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string tmp_name = ".";
  tmp_name += target.filename().string();
  tmp_name += ".tmp";
  const std::string tmp = (dir / tmp_name).string();
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) throw std::runtime_error("cannot write '" + tmp + "': " + std::strerror(errno));
  for (const std::span<const uint8_t> content : parts) {
    size_t done = 0;
    while (done < content.size()) {
      const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
      if (n < 0) {
        if (errno == EINTR) continue;
        const std::string reason = std::strerror(errno);
        ::close(fd);
        ::unlink(tmp.c_str());
        throw std::runtime_error("cannot write '" + tmp + "': " + reason);
      }
      done += static_cast<size_t>(n);
    }
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot sync '" + tmp + "': " + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "': " + reason);
  }
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

void WriteFileAtomic(const std::string& path, const std::string& content) {
  const std::span<const uint8_t> part(reinterpret_cast<const uint8_t*>(content.data()), content.size());
  WriteFileAtomic(path, std::span<const std::span<const uint8_t>>(&part, 1));
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header, bool append)
    : path_(path), columns_(header.size()) {
  file_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (file_ == nullptr) throw std::runtime_error("cannot open '" + path + "': " + std::strerror(errno));
  if (!append) {
    Row(header);
    rows_ = 0;
    Flush();
  }
}

void CsvWriter::Sync() {
  Flush();
  ::fsync(fileno(file_));
}

int64_t TruncateCsv(const std::string& path, const std::vector<std::string>& header, int64_t rows) {
  std::string joined;
  for (size_t i = 0; i < header.size(); ++i) joined += (i ? "," : "") + header[i];
  const std::string text = ReadFile(path);
  const size_t first_end = text.find('\n');
  if (text.substr(0, first_end) != joined) {
    throw InputError("'" + path + "' does not start with the expected header '" + joined + "'");
  }
  size_t end = first_end + 1;
  int64_t kept = 0;
  while (kept < rows) {
    const size_t next = text.find('\n', end);
    if (next == std::string::npos) break;  // a cut-off last line is dropped
    end = next + 1;
    ++kept;
  }
  WriteFileAtomic(path, text.substr(0, end));
  return kept;
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvWriter::Row(const std::vector<std::string>& cells) {
  ASYNCRL_CHECK_EQ(cells.size(), columns_);
  for (size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) std::fputc(',', file_);
    std::fputs(cells[i].c_str(), file_);
  }
  std::fputc('\n', file_);
  ++rows_;
}

void CsvWriter::Flush() {
  if (std::fflush(file_) != 0) throw std::runtime_error("cannot write '" + path_ + "': " + std::strerror(errno));
}

std::string FormatDouble(double value) {
  if (!std::isfinite(value)) return "nan";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, res.ptr);
}

namespace {
std::string JsonString(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}
}  // namespace

JsonObject& JsonObject::Add(const std::string& key, const std::string& value) {
  fields_.emplace_back(key, JsonString(value));
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, double value) {
  fields_.emplace_back(key, std::isfinite(value) ? FormatDouble(value) : "null");
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, int64_t value) {
  fields_.emplace_back(key, std::to_string(value));
  return *this;
}
JsonObject& JsonObject::Add(const std::string& key, bool value) {
  fields_.emplace_back(key, value ? "true" : "false");
  return *this;
}

JsonObject& JsonObject::Add(const std::string& key, const std::vector<double>& values) {
  std::string text = "[";
  for (size_t i = 0; i < values.size(); ++i) {
    text += i ? ", " : "";
    text += std::isfinite(values[i]) ? FormatDouble(values[i]) : "null";
  }
  fields_.emplace_back(key, text + "]");
  return *this;
}

std::string JsonObject::ToString() const {
  std::string out = "{\n";
  for (size_t i = 0; i < fields_.size(); ++i) {
    out += "  " + JsonString(fields_[i].first) + ": " + fields_[i].second;
    out += i + 1 < fields_.size() ? ",\n" : "\n";
  }
  return out + "}\n";
}

}  // namespace asyncrl::io
