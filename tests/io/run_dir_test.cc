#include "asyncrl/io/run_dir.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "asyncrl/util/error.h"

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

TEST(Json, FlatObjectFormatsEveryType) {
  JsonObject j;
  j.Add("s", "quote\" back\\ nl\n").Add("d", 0.1).Add("nan", NAN).Add("i", int64_t{-3}).Add("b", true);
  EXPECT_EQ(j.ToString(),
            "{\n  \"s\": \"quote\\\" back\\\\ nl\\n\",\n  \"d\": 0.1,\n  \"nan\": null,\n  \"i\": -3,\n  \"b\": true\n}\n");
}

TEST(Json, ArraysOfDoubles) {
  JsonObject j;
  j.Add("r", std::vector<double>{500.0, 0.5, NAN}).Add("e", std::vector<double>{});
  EXPECT_EQ(j.ToString(), "{\n  \"r\": [500, 0.5, null],\n  \"e\": []\n}\n");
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
