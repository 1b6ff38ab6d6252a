// The run directory and the files in it: creation without clobbering, CSV appenders and
// their cut-back on resume. Every write goes through io/file.h (IoError on failure, fault
// injection); JsonObject lives in io/json.h.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "asyncrl/io/file.h"
#include "asyncrl/io/json.h"

namespace asyncrl::io {

// runs/<stem of config_path>-<UTC yyyymmdd-hhmmss>
std::string DefaultRunDir(const std::string& config_path);

// Creates the directory (and its parents). Throws InputError when it exists and is not
// empty (a run is never overwritten) or cannot be created or written.
void CreateRunDir(const std::string& path);

// Reads a whole file; throws InputError naming it when it cannot.
std::string ReadFile(const std::string& path);

// An append-only CSV file with a fixed header. Rows are buffered and reach the file at
// Flush() (or when the buffer passes kBufferBytes); any failure throws IoError naming the
// file, and the rows of a failed write are dropped (a partial last line they may leave is
// what TruncateCsv removes on resume).
class CsvWriter {
 public:
  static constexpr size_t kBufferBytes = 64 * 1024;
  // append = false: creates the file and writes the header; true: appends rows to an
  // existing file (whose header the caller has checked, see TruncateCsv).
  CsvWriter(const std::string& path, const std::vector<std::string>& header, bool append = false);
  ~CsvWriter();  // writes what is buffered, ignoring errors (call Flush() to see them)
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void Row(const std::vector<std::string>& cells);
  void Flush();
  // Flush and fsync: the rows survive a crash of the machine, not only of the process.
  void Sync();
  int64_t rows() const { return rows_; }
  const std::string& path() const { return file_.path(); }

 private:
  OutFile file_;
  std::string buffer_;  // rows not yet written
  int64_t rows_ = 0;
  size_t columns_;
};

// Cuts a CSV file back to its header and first `rows` rows, in place: one streaming pass
// over the rows kept (bounded memory, no second copy of the file on disk), then ftruncate
// and fsync. A cut-off last line is dropped. Returns the rows kept (fewer if the file had
// fewer). Throws InputError when the file does not exist or its header differs, IoError
// when reading or cutting it fails.
int64_t TruncateCsv(const std::string& path, const std::vector<std::string>& header, int64_t rows);

// Shortest text that reads back as the same double ("nan"/"inf" spelt as JSON null).
std::string FormatDouble(double value);

}  // namespace asyncrl::io
