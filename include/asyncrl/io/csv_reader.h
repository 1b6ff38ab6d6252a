// Reading a run's CSV files (metrics.csv, episodes.csv, eval.csv) one row at a time
// through a fixed buffer, so that memory does not grow with the file: a run of days has
// an episodes.csv of tens of GB, and every reader of it streams.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

namespace asyncrl::io {

class CsvReader {
 public:
  // A row longer than this is skipped as damaged (counted in skipped_rows()).
  static constexpr size_t kMaxLineBytes = 1 << 16;

  // Opens path and reads its header line. Throws InputError naming the file when it
  // cannot be opened, or when it is empty and allow_empty is false; an empty file read
  // with allow_empty has no columns and no rows (empty() is true).
  explicit CsvReader(const std::string& path, bool allow_empty = false);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;

  const std::string& path() const { return path_; }
  const std::vector<std::string>& header() const { return header_; }
  bool empty() const { return header_.empty(); }
  // The index of a column, -1 when the header has none of that name.
  int Find(std::string_view column) const;
  // The same, but a missing column is an InputError "'<path>' has no column '<name>'".
  int Require(std::string_view column) const;

  // Moves to the next complete row; false at the end of the file. Complete: ended by a
  // newline (the text after the last newline is a row still being written, or cut off by
  // a kill) and with exactly header().size() fields; other lines are skipped and counted.
  // Blank lines are ignored.
  bool Next();
  // A cell of the current row as a number: NaN where it is not one (empty, "nan", text).
  double Number(int column) const;
  // A cell of the current row as written.
  std::string_view Text(int column) const;

  int64_t rows() const { return rows_; }                  // complete rows read so far
  int64_t skipped_rows() const { return skipped_rows_; }  // damaged or cut-off lines

 private:
  // The next line without its newline (and a trailing '\r'); false at the end. A line
  // not ended by a newline at the end of the file is dropped (counted as skipped).
  bool NextLine(std::string_view* line);
  bool Fill();  // reads more of the file behind what is unread; false when nothing came

  std::string path_;
  std::FILE* file_ = nullptr;
  std::vector<char> buffer_;
  size_t begin_ = 0, end_ = 0;  // the unread bytes are buffer_[begin_, end_)
  bool eof_ = false;
  std::vector<std::string> header_;
  std::string_view line_;               // the current row, inside buffer_
  std::vector<uint32_t> field_starts_;  // per column, offset in line_ (one more: the end + 1)
  int64_t rows_ = 0;
  int64_t skipped_rows_ = 0;
};

}  // namespace asyncrl::io
