// The run directory and the small files in it: creation without clobbering, atomic
// whole-file writes, CSV appenders and the one-line JSON writer of summary.json.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace asyncrl::io {

// runs/<stem of config_path>-<UTC yyyymmdd-hhmmss>
std::string DefaultRunDir(const std::string& config_path);

// Creates the directory (and its parents). Throws InputError when it exists and is not
// empty (a run is never overwritten) or cannot be created or written.
void CreateRunDir(const std::string& path);

// Writes content to path via a temporary file in the same folder: write, fsync, rename,
// fsync the folder. Readers see the old file or the new one, never half of one.
void WriteFileAtomic(const std::string& path, const std::string& content);
// The same for content in pieces, written in order without joining them (a checkpoint's
// sections are written straight from where they are held, not copied into one buffer).
void WriteFileAtomic(const std::string& path, std::span<const std::span<const uint8_t>> parts);

// Reads a whole file; throws InputError naming it when it cannot.
std::string ReadFile(const std::string& path);

// An append-only CSV file with a fixed header; rows are flushed by Flush().
class CsvWriter {
 public:
  // append = false: creates the file and writes the header; true: appends rows to an
  // existing file (whose header the caller has checked, see TruncateCsv).
  CsvWriter(const std::string& path, const std::vector<std::string>& header, bool append = false);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  void Row(const std::vector<std::string>& cells);
  void Flush();
  // Flush and fsync: the rows survive a crash of the machine, not only of the process.
  void Sync();
  int64_t rows() const { return rows_; }

 private:
  std::string path_;
  int64_t rows_ = 0;
  std::FILE* file_ = nullptr;
  size_t columns_;
};

// Cuts a CSV file back to its header and first `rows` rows (atomically); throws
// InputError if the header differs. Returns the rows kept (fewer if the file had fewer).
int64_t TruncateCsv(const std::string& path, const std::vector<std::string>& header, int64_t rows);

// Shortest text that reads back as the same double ("nan"/"inf" spelt as JSON null).
std::string FormatDouble(double value);

// A flat JSON object built in insertion order.
class JsonObject {
 public:
  JsonObject& Add(const std::string& key, const std::string& value);
  JsonObject& Add(const std::string& key, const char* value) { return Add(key, std::string(value)); }
  JsonObject& Add(const std::string& key, double value);
  JsonObject& Add(const std::string& key, int64_t value);
  JsonObject& Add(const std::string& key, int value) { return Add(key, static_cast<int64_t>(value)); }
  JsonObject& Add(const std::string& key, bool value);
  JsonObject& Add(const std::string& key, const std::vector<double>& values);  // an array; non-finite: null
  std::string ToString() const;  // pretty-printed, one key per line

 private:
  std::vector<std::pair<std::string, std::string>> fields_;  // key, JSON text of the value
};

}  // namespace asyncrl::io
