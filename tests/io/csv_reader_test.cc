#include "asyncrl/io/csv_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "asyncrl/util/error.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

std::string Write(const std::string& name, const std::string& text) {
  const fs::path dir = fs::temp_directory_path() / ("asyncrl-csv-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}

TEST(CsvReader, ReadsRowsByColumnAndSkipsDamagedAndCutOffLines) {
  // a short row, a long row, a blank line, CRLF, a cell that is no number, and a last line
  // without its newline (a row still being written)
  const std::string path = Write("rows.csv", "a,b,c\n1,2,3\n4,5\n\n6,7,8,9\n10,x,1e-05\r\n-1.5,nan,2\n7,8,9");
  CsvReader in(path);
  ASSERT_EQ(in.header(), (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(in.Find("c"), 2);
  EXPECT_EQ(in.Find("d"), -1);
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(0), 1.0);
  EXPECT_EQ(in.Number(2), 3.0);
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(0), 10.0);
  EXPECT_TRUE(std::isnan(in.Number(1)));
  EXPECT_EQ(in.Text(1), "x");
  EXPECT_EQ(in.Number(2), 1e-05);  // the '\r' of a CRLF line is not part of the cell
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(0), -1.5);
  EXPECT_TRUE(std::isnan(in.Number(1)));
  EXPECT_FALSE(in.Next());
  EXPECT_FALSE(in.Next());
  EXPECT_EQ(in.rows(), 3);
  EXPECT_EQ(in.skipped_rows(), 3);  // 4,5 and 6,7,8,9 and the cut-off 7,8,9
}

// Rows cross the read buffer's edges: every one of them comes back whole, in order.
TEST(CsvReader, RowsAcrossBufferEdgesComeBackWhole) {
  std::string text = "i,half,name\n";
  const int n = 200000;  // about 4 MB: several buffer fills
  for (int i = 0; i < n; ++i)
    text += std::to_string(i) + "," + std::to_string(i * 0.5) + ",row" + std::to_string(i) + "\n";
  CsvReader in(Write("long.csv", text));
  int i = 0;
  while (in.Next()) {
    ASSERT_EQ(in.Number(0), i) << "row " << i;
    ASSERT_EQ(in.Number(1), i * 0.5) << "row " << i;
    ASSERT_EQ(in.Text(2), "row" + std::to_string(i));
    ++i;
  }
  EXPECT_EQ(i, n);
  EXPECT_EQ(in.skipped_rows(), 0);
}

// A line longer than the reader holds is skipped, the rows after it are read.
TEST(CsvReader, ALineTooLongIsSkipped) {
  const std::string path =
      Write("too-long.csv", "a,b\n1,2\n" + std::string(CsvReader::kMaxLineBytes * 3, '7') + ",1\n3,4\n");
  CsvReader in(path);
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(0), 1.0);
  ASSERT_TRUE(in.Next());
  EXPECT_EQ(in.Number(0), 3.0);
  EXPECT_FALSE(in.Next());
  EXPECT_EQ(in.skipped_rows(), 1);
}

TEST(CsvReader, MissingEmptyAndColumnErrorsNameTheFile) {
  try {
    CsvReader in("/nonexistent-asyncrl/metrics.csv");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read '/nonexistent-asyncrl/metrics.csv'"), std::string::npos);
  }
  const std::string empty = Write("empty.csv", "");
  EXPECT_THROW(CsvReader{empty}, InputError);
  CsvReader allowed(empty, /*allow_empty=*/true);
  EXPECT_TRUE(allowed.empty());
  EXPECT_FALSE(allowed.Next());
  CsvReader header_only(Write("header.csv", "a,b\n"));
  EXPECT_FALSE(header_only.Next());
  try {
    header_only.Require("wall_s");
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("header.csv' has no column 'wall_s'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace asyncrl::io
