#include "asyncrl/io/csv_reader.h"

#include <fcntl.h>

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>

#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

// read in pieces of this size; a line has to fit in the buffer behind what is unread
constexpr size_t kReadBytes = size_t{1} << 20;

}  // namespace

CsvReader::CsvReader(const std::string& path, bool allow_empty)
    : path_(path), buffer_(kReadBytes + CsvReader::kMaxLineBytes) {
  file_ = std::fopen(path.c_str(), "rb");
  if (file_ == nullptr) throw InputError("cannot read '" + path + "': " + std::strerror(errno));
  // one pass from start to end: let the kernel read ahead and drop pages behind
  ::posix_fadvise(fileno(file_), 0, 0, POSIX_FADV_SEQUENTIAL);
  std::string_view line;
  if (!NextLine(&line)) {
    skipped_rows_ = 0;  // a header cut off while being written is no row
    if (allow_empty) return;
    std::fclose(file_);
    file_ = nullptr;
    throw InputError("'" + path + "' is empty (no header)");
  }
  size_t start = 0;
  while (true) {
    const size_t comma = line.find(',', start);
    header_.emplace_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  field_starts_.resize(header_.size() + 1);
}

CsvReader::~CsvReader() {
  if (file_ != nullptr) std::fclose(file_);
}

int CsvReader::Find(std::string_view column) const {
  for (size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column) return static_cast<int>(i);
  }
  return -1;
}

int CsvReader::Require(std::string_view column) const {
  const int i = Find(column);
  if (i < 0) throw InputError("'" + path_ + "' has no column '" + std::string(column) + "'");
  return i;
}

bool CsvReader::Fill() {
  if (eof_) return false;
  if (begin_ > 0) {
    std::memmove(buffer_.data(), buffer_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  const size_t room = buffer_.size() - end_;
  if (room == 0) return false;
  const size_t got = std::fread(buffer_.data() + end_, 1, room, file_);
  if (got < room) {
    if (std::ferror(file_)) throw InputError("cannot read '" + path_ + "': " + std::strerror(errno));
    eof_ = true;
  }
  end_ += got;
  return got > 0;
}

bool CsvReader::NextLine(std::string_view* line) {
  bool discarding = false;  // inside a line too long for the buffer
  size_t searched = begin_;
  while (true) {
    const char* data = buffer_.data();
    const void* nl = std::memchr(data + searched, '\n', end_ - searched);
    if (nl != nullptr) {
      const size_t at = static_cast<size_t>(static_cast<const char*>(nl) - data);
      const size_t from = begin_;
      begin_ = at + 1;
      if (discarding || at - from > kMaxLineBytes) {
        ++skipped_rows_;
        discarding = false;
        searched = begin_;
        continue;
      }
      size_t len = at - from;
      if (len > 0 && data[from + len - 1] == '\r') --len;
      *line = std::string_view(data + from, len);
      return true;
    }
    if (end_ - begin_ >= kMaxLineBytes) {
      discarding = true;  // keep reading, but not this line
      begin_ = end_;
    }
    const size_t unread = end_ - begin_;
    if (!Fill()) {
      if (end_ > begin_ || discarding) ++skipped_rows_;  // a last line without its newline
      begin_ = end_;
      return false;
    }
    searched = begin_ + unread;
  }
}

bool CsvReader::Next() {
  if (header_.empty()) return false;
  std::string_view line;
  while (NextLine(&line)) {
    if (line.empty()) continue;
    size_t field = 0;
    field_starts_[0] = 0;
    bool ok = true;
    for (size_t i = 0; i < line.size(); ++i) {
      if (line[i] != ',') continue;
      if (++field >= header_.size()) {
        ok = false;
        break;
      }
      field_starts_[field] = static_cast<uint32_t>(i + 1);
    }
    if (!ok || field + 1 != header_.size()) {
      ++skipped_rows_;
      continue;
    }
    field_starts_[header_.size()] = static_cast<uint32_t>(line.size() + 1);
    line_ = line;
    ++rows_;
    return true;
  }
  return false;
}

std::string_view CsvReader::Text(int column) const {
  const size_t c = static_cast<size_t>(column);
  ASYNCRL_CHECK(c < header_.size());
  const uint32_t from = field_starts_[c];
  return line_.substr(from, field_starts_[c + 1] - 1 - from);
}

double CsvReader::Number(int column) const {
  const std::string_view cell = Text(column);
  double v = NAN;
  const auto [end, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
  if (ec != std::errc() || end != cell.data() + cell.size()) return NAN;
  return v;
}

}  // namespace asyncrl::io
