#include "asyncrl/io/run_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "asyncrl/util/error.h"
#include "io/io_test_util.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

fs::path Temp(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("asyncrl-rundir-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  return p;
}

TEST(RunDir, CreatesNewAndEmptyButNeverReusesAFullOne) {
  const fs::path p = Temp("create");
  CreateRunDir((p / "nested" / "run").string());
  EXPECT_TRUE(fs::is_directory(p / "nested" / "run"));
  EXPECT_TRUE(fs::is_empty(p / "nested" / "run"));  // the write probe is cleaned up
  CreateRunDir((p / "nested" / "run").string());     // empty: fine
  std::ofstream(p / "nested" / "run" / "metrics.csv") << "x\n";
  try {
    CreateRunDir((p / "nested" / "run").string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already exists and is not empty"), std::string::npos) << e.what();
  }
  std::ofstream(p / "afile") << "x";
  EXPECT_THROW(CreateRunDir((p / "afile").string()), InputError);
  EXPECT_THROW(CreateRunDir("/proc/asyncrl-no"), InputError);
  fs::remove_all(p);
}

TEST(RunDir, AtomicWriteReplacesWholeFileAndLeavesNoTemporary) {
  const fs::path p = Temp("atomic");
  fs::create_directories(p);
  WriteFileAtomic((p / "summary.json").string(), "first");
  WriteFileAtomic((p / "summary.json").string(), "second, longer");
  EXPECT_EQ(ReadFile((p / "summary.json").string()), "second, longer");
  int files = 0;
  for (const auto& e : fs::directory_iterator(p)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
  EXPECT_THROW(WriteFileAtomic((p / "missing-dir" / "x").string(), "y"), std::runtime_error);
  EXPECT_THROW(ReadFile((p / "nope").string()), InputError);
  fs::remove_all(p);
}

TEST(RunDir, CsvWriterWritesHeaderAndRows) {
  const fs::path p = Temp("csv");
  fs::create_directories(p);
  {
    CsvWriter w((p / "m.csv").string(), {"a", "b"});
    w.Row({"1", "2"});
    w.Flush();
    EXPECT_THROW(w.Row({"only one"}), InternalError);
  }
  EXPECT_EQ(ReadFile((p / "m.csv").string()), "a,b\n1,2\n");
  fs::remove_all(p);
}

using testing::InChild;
using testing::Names;
using testing::ScratchDir;
using testing::Slurp;
using testing::WriteError;

class CsvWriterFault : public ::testing::TestWithParam<int> {};

// the 2nd write of metrics.csv after the header fails: one IoError naming the file, the
// rows written before intact, the failed flush's rows dropped (not written twice by a
// later flush)
TEST_P(CsvWriterFault, AFailedFlushIsAnIoErrorAndKeepsTheRowsBefore) {
  const fs::path dir = ScratchDir("csvfault");
  const std::string path = (dir / "metrics.csv").string();
  CsvWriter w(path, {"a", "b"});
  {
    const fault::Scoped faults({.path_glob = "metrics.csv", .error = GetParam(), .after = 1});
    w.Row({"1", "2"});
    w.Flush();
    w.Row({"3", "4"});
    try {
      w.Flush();
      FAIL() << "expected IoError";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), WriteError(path, GetParam()));
      EXPECT_EQ(e.path(), path);
      EXPECT_EQ(e.error_number(), GetParam());
    }
    EXPECT_EQ(Slurp(path), "a,b\n1,2\n");
  }
  w.Row({"5", "6"});
  w.Flush();
  EXPECT_EQ(Slurp(path), "a,b\n1,2\n5,6\n");
  EXPECT_EQ(w.rows(), 3);
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Errnos, CsvWriterFault, ::testing::Values(ENOSPC, EIO, EFBIG));

TEST(CsvWriter, HeaderOpenAndSyncFailuresAreIoErrors) {
  const fs::path dir = ScratchDir("csvstage");
  const std::string path = (dir / "eval.csv").string();
  {
    const fault::Scoped faults({.path_glob = "eval.csv", .error = ENOSPC});
    EXPECT_THROW(CsvWriter w(path, {"a"}), IoError);  // the header's write
  }
  {
    const fault::Scoped faults({.path_glob = "eval.csv", .error = EACCES, .op = fault::Op::kOpen});
    EXPECT_THROW(CsvWriter w(path, {"a"}, /*append=*/true), IoError);
  }
  CsvWriter w(path, {"a"});
  w.Row({"1"});
  {
    const fault::Scoped faults({.path_glob = "eval.csv", .error = EIO, .op = fault::Op::kSync});
    EXPECT_THROW(w.Sync(), IoError);
  }
  EXPECT_EQ(Slurp(path), "a\n1\n");  // written, only the fsync failed
  fs::remove_all(dir);
}

TEST(CsvWriter, ABigBufferReachesTheFileWithoutAFlushAndTheRestAtDestruction) {
  const fs::path dir = ScratchDir("csvbuf");
  const std::string path = (dir / "episodes.csv").string();
  size_t bytes = 0;
  {
    CsvWriter w(path, {"x"});
    const std::string cell(99, 'r');
    for (int i = 0; i < 1000; ++i) w.Row({cell});  // 100 KB > kBufferBytes
    bytes = fs::file_size(path);
    EXPECT_GE(bytes, CsvWriter::kBufferBytes);
  }
  EXPECT_EQ(fs::file_size(path), 2 + 1000 * 100u);
  EXPECT_LT(bytes, fs::file_size(path));
  fs::remove_all(dir);
}

TEST(CsvWriter, ARealFileSizeLimitIsEfbig) {
  const fs::path dir = ScratchDir("csvfsize");
  const std::string path = (dir / "episodes.csv").string();
  const std::string failure = InChild({.file_size = 10000}, [&]() -> std::string {
    CsvWriter w(path, {"wall_s", "return"});
    for (int i = 0; i < 100000; ++i) {
      w.Row({std::to_string(i), "500"});
      try {
        w.Flush();
      } catch (const IoError& e) {
        if (std::string(e.what()) != WriteError(path, EFBIG)) return std::string("wrong message: ") + e.what();
        return fs::file_size(path) <= 10000 ? "" : "file larger than the limit";
      }
    }
    return "no IoError";
  });
  EXPECT_EQ(failure, "");
  fs::remove_all(dir);
}

void WriteText(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }

TEST(TruncateCsv, CutsBackInPlaceAndDropsACutOffLine) {
  const fs::path dir = ScratchDir("trunc");
  const fs::path p = dir / "metrics.csv";
  WriteText(p, "a,b\n1,2\n3,4\n5,6\n7,");
  EXPECT_EQ(TruncateCsv(p.string(), {"a", "b"}, 2), 2);
  EXPECT_EQ(Slurp(p), "a,b\n1,2\n3,4\n");
  EXPECT_EQ(TruncateCsv(p.string(), {"a", "b"}, 10), 2);  // fewer rows than asked: all kept
  EXPECT_EQ(Slurp(p), "a,b\n1,2\n3,4\n");
  WriteText(p, "a,b\n1,2\n3,");
  EXPECT_EQ(TruncateCsv(p.string(), {"a", "b"}, 10), 1);
  EXPECT_EQ(Slurp(p), "a,b\n1,2\n");
  EXPECT_EQ(TruncateCsv(p.string(), {"a", "b"}, 0), 0);
  EXPECT_EQ(Slurp(p), "a,b\n");
  WriteText(p, "a,b");  // the header cut off before its newline
  EXPECT_EQ(TruncateCsv(p.string(), {"a", "b"}, 3), 0);
  EXPECT_EQ(Slurp(p), "a,b\n");
  EXPECT_EQ(Names(dir), std::vector<std::string>{"metrics.csv"});
  fs::remove_all(dir);
}

TEST(TruncateCsv, AnotherHeaderOrNoFileIsInputError) {
  const fs::path dir = ScratchDir("trunchead");
  const fs::path p = dir / "episodes.csv";
  for (const std::string text : {"a,c\n1,2\n", "a,b,c\n1,2,3\n", "a\n1\n", "", "a,"}) {
    WriteText(p, text);
    try {
      TruncateCsv(p.string(), {"a", "b"}, 0);
      ADD_FAILURE() << "'" << text << "': no error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("does not start with the expected header 'a,b'"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(Slurp(p), text);  // untouched
  }
  EXPECT_THROW(TruncateCsv((dir / "missing.csv").string(), {"a", "b"}, 0), InputError);
  fs::remove_all(dir);
}

TEST(TruncateCsv, AFailedCutIsAnIoErrorAndLeavesTheFile) {
  const fs::path dir = ScratchDir("truncfault");
  const fs::path p = dir / "eval.csv";
  WriteText(p, "a\n1\n2\n");
  for (const fault::Op op : {fault::Op::kOpen, fault::Op::kWrite}) {
    const fault::Scoped faults({.path_glob = "eval.csv", .error = EIO, .op = op});
    try {
      TruncateCsv(p.string(), {"a"}, 1);
      ADD_FAILURE() << "no error";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), WriteError(p.string(), EIO));
    }
    EXPECT_EQ(Slurp(p), "a\n1\n2\n");
  }
  {
    const fault::Scoped faults({.path_glob = "eval.csv", .error = EIO, .op = fault::Op::kSync});
    EXPECT_THROW(TruncateCsv(p.string(), {"a"}, 1), IoError);
  }
  fs::remove_all(dir);
}

// resume cuts a 1.5 GB episodes.csv back: one streaming pass in bounded memory, in place
// (no copy: it works under a file size limit far below the file's size). A million rows
// (~27 MB) under a 16 MiB address-space headroom and a 1 MiB file size limit: loading
// the file, or writing a cut copy of it, fails.
TEST(TruncateCsv, StreamsInBoundedMemoryAndNeedsNoSpaceForACopy) {
  const fs::path dir = ScratchDir("truncbig");
  const fs::path p = dir / "episodes.csv";
  const std::vector<std::string> header = {"wall_s", "global_steps", "worker", "return", "length"};
  constexpr int64_t kRows = 1000000, kKeep = 600000;
  uint64_t end_of_kept = 0;
  {
    CsvWriter w(p.string(), header);
    end_of_kept = fs::file_size(p);
    for (int64_t i = 0; i < kRows; ++i) {
      const std::vector<std::string> row = {FormatDouble(static_cast<double>(i) * 0.001), std::to_string(i * 16),
                                            std::to_string(i % 16), FormatDouble(static_cast<double>(i % 500)),
                                            std::to_string(i % 500)};
      if (i < kKeep) {
        for (const auto& c : row) end_of_kept += c.size() + 1;  // a ',' or the '\n'
      }
      w.Row(row);
    }
  }
  const uintmax_t size = fs::file_size(p);
  ASSERT_GT(size, 24u << 20);
  testing::ChildLimits limits{.file_size = 1 << 20};
#if !defined(ASYNCRL_SANITIZE_address) && !defined(ASYNCRL_SANITIZE_thread)
  limits.address_headroom = 16L << 20;
#endif
  const auto t0 = std::chrono::steady_clock::now();
  const std::string failure = InChild(limits, [&]() -> std::string {
    const int64_t kept = TruncateCsv(p.string(), header, kKeep);
    return kept == kKeep ? "" : "kept " + std::to_string(kept);
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(failure, "");
  EXPECT_EQ(fs::file_size(p), end_of_kept);
  EXPECT_LT(seconds, 5.0);
  // the last row kept is whole and the next one gone
  std::ifstream in(p, std::ios::binary);
  in.seekg(static_cast<std::streamoff>(end_of_kept) - 64);
  std::string tail(64, '\0');
  in.read(tail.data(), 64);
  EXPECT_EQ(tail.substr(tail.rfind('\n', 62) + 1), FormatDouble(599999.0 * 0.001) + ",9599984,15,499,499\n") << tail;
  fs::remove_all(dir);
}

TEST(FormatDouble, ShortestRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, 475.0, -1e-300, 123456789.125}) {
    EXPECT_EQ(std::stod(FormatDouble(v)), v) << FormatDouble(v);
  }
  EXPECT_EQ(FormatDouble(0.1), "0.1");
  EXPECT_EQ(FormatDouble(NAN), "nan");
}

}  // namespace
}  // namespace asyncrl::io
