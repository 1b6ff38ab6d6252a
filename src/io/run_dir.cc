#include "asyncrl/io/run_dir.h"

#include <fcntl.h>
#include <sys/stat.h>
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
  if (const int e = ProbeWritableDir(path)) {
    fs::remove(path, ec);  // only removes it if empty, i.e. if we made it
    throw InputError("run directory '" + path + "' is not writable: " + std::strerror(e));
  }
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header, bool append)
    : file_(path, append ? OutFile::Mode::kAppend : OutFile::Mode::kCreate), columns_(header.size()) {
  if (!append) {
    Row(header);
    rows_ = 0;
    Flush();
  }
}

CsvWriter::~CsvWriter() {
  try {
    Flush();
  } catch (const std::exception&) {
    // the error that matters was (or will be) reported by the Flush the caller made
  }
}

void CsvWriter::Row(const std::vector<std::string>& cells) {
  ASYNCRL_CHECK_EQ(cells.size(), columns_);
  for (size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) buffer_ += ',';
    buffer_ += cells[i];
  }
  buffer_ += '\n';
  ++rows_;
  if (buffer_.size() >= kBufferBytes) Flush();
}

void CsvWriter::Flush() {
  if (buffer_.empty()) return;
  std::string pending;
  pending.swap(buffer_);  // on failure these rows are dropped, not written twice later
  file_.Write(pending);
  pending.clear();
  buffer_.swap(pending);  // keeps the capacity
}

void CsvWriter::Sync() {
  Flush();
  file_.Sync();
}

namespace {
// the file's descriptor, closed on every way out
struct Fd {
  int fd;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};
}  // namespace

int64_t TruncateCsv(const std::string& path, const std::vector<std::string>& header, int64_t rows) {
  std::string joined;
  for (size_t i = 0; i < header.size(); ++i) joined += (i ? "," : "") + header[i];
  const auto bad_header = [&] {
    return InputError("'" + path + "' does not start with the expected header '" + joined + "'");
  };
  if (const int e = fault::Check(path, fault::Op::kOpen)) ThrowIoError(path, e);
  const Fd file{::open(path.c_str(), O_RDWR | O_CLOEXEC)};
  if (file.fd < 0) {
    if (errno == ENOENT || errno == ENOTDIR) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
    ThrowIoError(path, errno);
  }
  // one pass over the header and the rows kept, a chunk at a time: `end` is the byte
  // offset just past the last complete line kept
  constexpr size_t kChunk = 1 << 20;
  std::vector<char> chunk(kChunk);
  std::string first_line;  // the header as read, at most joined.size() + 1 bytes
  bool header_done = false;
  off_t offset = 0;  // of chunk[0] in the file
  off_t end = 0;
  int64_t kept = 0;
  while (!header_done || kept < rows) {
    ssize_t n = ::pread(file.fd, chunk.data(), kChunk, offset);
    if (n < 0) {
      if (errno == EINTR) continue;
      ThrowIoError(path, errno, "read");
    }
    if (n == 0) break;
    const char* p = chunk.data();
    const char* const stop = chunk.data() + n;
    if (!header_done) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(stop - p)));
      first_line.append(p, nl != nullptr ? nl : stop);
      if (first_line.size() > joined.size()) throw bad_header();
      if (nl == nullptr) {
        offset += n;
        continue;
      }
      if (first_line != joined) throw bad_header();
      header_done = true;
      p = nl + 1;
      end = offset + (p - chunk.data());
    }
    while (kept < rows && p < stop) {
      const char* nl = static_cast<const char*>(std::memchr(p, '\n', static_cast<size_t>(stop - p)));
      if (nl == nullptr) break;
      p = nl + 1;
      end = offset + (p - chunk.data());
      ++kept;
    }
    offset += n;
  }
  if (!header_done) {
    // nothing but the header, without its newline (cut off mid-write): complete it
    if (first_line != joined) throw bad_header();
    end = static_cast<off_t>(joined.size());
    if (const int e = fault::Check(path, fault::Op::kWrite)) ThrowIoError(path, e);
    if (::ftruncate(file.fd, end) != 0 || ::pwrite(file.fd, "\n", 1, end) != 1) ThrowIoError(path, errno);
    if (const int e = fault::Check(path, fault::Op::kSync)) ThrowIoError(path, e);
    if (::fsync(file.fd) != 0) ThrowIoError(path, errno);
    return 0;
  }
  struct stat st {};
  if (::fstat(file.fd, &st) != 0) ThrowIoError(path, errno, "read");
  if (st.st_size == end) return kept;  // already cut where it should be
  if (const int e = fault::Check(path, fault::Op::kWrite)) ThrowIoError(path, e);
  if (::ftruncate(file.fd, end) != 0) ThrowIoError(path, errno);
  if (const int e = fault::Check(path, fault::Op::kSync)) ThrowIoError(path, e);
  if (::fsync(file.fd) != 0) ThrowIoError(path, errno);
  return kept;
}

std::string FormatDouble(double value) {
  if (!std::isfinite(value)) return "nan";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  return std::string(buf, res.ptr);
}

}  // namespace asyncrl::io
