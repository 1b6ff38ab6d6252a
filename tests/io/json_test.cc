#include "asyncrl/io/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "asyncrl/util/error.h"
#include "io/io_test_util.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

TEST(Json, FlatObjectFormatsEveryType) {
  JsonObject j;
  j.Add("s", "quote\" back\\ nl\n").Add("d", 0.1).Add("nan", NAN).Add("i", int64_t{-3}).Add("b", true);
  EXPECT_EQ(
      j.ToString(),
      "{\n  \"s\": \"quote\\\" back\\\\ nl\\n\",\n  \"d\": 0.1,\n  \"nan\": null,\n  \"i\": -3,\n  \"b\": true\n}\n");
}

TEST(Json, ArraysOfDoublesStayOnTheirKeysLine) {
  JsonObject j;
  j.Add("r", std::vector<double>{500.0, 0.5, NAN, INFINITY}).Add("e", std::vector<double>{});
  EXPECT_EQ(j.ToString(), "{\n  \"r\": [500.0, 0.5, null, null],\n  \"e\": []\n}\n");
  EXPECT_EQ(JsonObject().ToString(), "{\n}\n");
}

// a seed is a uint64: written as the number it is, not as a negative int64
TEST(Json, Uint64KeepsTheFullRange) {
  JsonObject j;
  j.Add("seed", std::numeric_limits<uint64_t>::max()).Add("small", uint64_t{7});
  EXPECT_EQ(j.ToString(), "{\n  \"seed\": 18446744073709551615,\n  \"small\": 7\n}\n");
}

TEST(Json, WhatIsWrittenReadsBackThroughReadJsonFile) {
  const fs::path dir = testing::ScratchDir("json");
  const std::string path = (dir / "summary.json").string();
  JsonObject j;
  j.Add("solved", true)
      .Add("wall_s", 12.25)
      .Add("seed", std::numeric_limits<uint64_t>::max())
      .Add("steps", int64_t{-1})
      .Add("name", "caf\xc3\xa9 \x01")
      .Add("returns", std::vector<double>{1.0, NAN});
  std::ofstream(path) << j.ToString();
  const nlohmann::json r = ReadJsonFile(path);
  EXPECT_EQ(r["solved"].get<bool>(), true);
  EXPECT_EQ(r["wall_s"].get<double>(), 12.25);
  EXPECT_EQ(r["seed"].get<uint64_t>(), std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(r["steps"].get<int64_t>(), -1);
  EXPECT_EQ(r["name"].get<std::string>(), "caf\xc3\xa9 \x01");
  EXPECT_TRUE(r["returns"][1].is_null());
  EXPECT_TRUE(ReadJsonFile((dir / "missing.json").string(), /*missing_ok=*/true).is_null());
  EXPECT_THROW(ReadJsonFile((dir / "missing.json").string()), InputError);
  std::ofstream(dir / "bad.json") << "{\"a\": 1,";
  try {
    ReadJsonFile((dir / "bad.json").string());
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find("cannot parse '" + (dir / "bad.json").string() + "'"), 0u) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::io
