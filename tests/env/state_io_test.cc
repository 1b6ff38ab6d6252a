#include "asyncrl/env/state_io.h"

#include <gtest/gtest.h>

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "asyncrl/util/error.h"

namespace asyncrl::env {
namespace {

std::vector<uint8_t> Sample(std::string_view name = "Demo-v0", uint32_t version = 3) {
  StateWriter w(name, version);
  w.payload().WriteF64(1.25);
  w.payload().WriteBool(true);
  return w.Finish();
}

std::string MessageOf(std::span<const uint8_t> bytes, std::string_view name = "Demo-v0", uint32_t version = 3) {
  try {
    OpenState(bytes, name, version);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(StateIo, RoundTrip) {
  const std::vector<uint8_t> bytes = Sample();
  // magic 4 + name 8+7 + version 4 + size 8 + payload 9
  EXPECT_EQ(bytes.size(), 4u + 15u + 4u + 8u + 9u);
  EXPECT_EQ(bytes[0], 'A');
  EXPECT_EQ(bytes[3], 'S');
  ByteReader r = OpenState(bytes, "Demo-v0", 3);
  EXPECT_EQ(r.ReadF64(), 1.25);
  EXPECT_TRUE(r.ReadBool());
  EXPECT_NO_THROW(r.ExpectEnd());
}

TEST(StateIo, MismatchesAreNamed) {
  const std::vector<uint8_t> bytes = Sample();
  EXPECT_NE(MessageOf(bytes, "Other-v1").find("a state of 'Demo-v0', this env is 'Other-v1'"), std::string::npos);
  EXPECT_NE(MessageOf(bytes, "Demo-v0", 4).find("format version 3, this build reads version 4"), std::string::npos);
  std::vector<uint8_t> shorter(bytes.begin(), bytes.end() - 1);
  EXPECT_NE(MessageOf(shorter).find("header says 9 payload bytes, 8 present"), std::string::npos);
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_NE(MessageOf(longer).find("header says 9 payload bytes, 10 present"), std::string::npos);
  std::vector<uint8_t> bad_magic = bytes;
  bad_magic[0] = 'X';
  EXPECT_NE(MessageOf(bad_magic).find("not an asyncrl env state"), std::string::npos);
  EXPECT_NE(MessageOf({}).find("too short"), std::string::npos);
  const std::vector<uint8_t> cut(bytes.begin(), bytes.begin() + 10);
  EXPECT_NE(MessageOf(cut).find("Demo-v0 state"), std::string::npos);
}

TEST(StateIo, RngRoundTripAndZeroRejected) {
  Rng rng(42);
  rng.NextU64();
  ByteWriter w;
  WriteRng(w, rng);
  ByteReader r(w.bytes(), "rng");
  EXPECT_EQ(ReadRng(r), rng.state());
  ByteWriter zero;
  for (int i = 0; i < 4; ++i) zero.WriteU64(0);
  ByteReader rz(zero.bytes(), "rng");
  EXPECT_THROW(ReadRng(rz), InputError);
}

// The episode log of the replayed envs (LunarLander, CarRacing): both action kinds round
// trip, and every inconsistency is named.
TEST(StateIo, EpisodeLogRoundTripsAndNamesEachBadField) {
  Rng start(7), current(8);
  current.NextU64();
  const std::vector<std::array<float, 3>> continuous = {{0.5f, -1.0f, 0.25f}, {0.0f, 1.0f, 0.0f}};
  const std::vector<std::array<float, 3>> discrete = {{4.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, {2.0f, 0.0f, 0.0f}};
  for (bool is_continuous : {true, false}) {
    const auto& actions = is_continuous ? continuous : discrete;
    ByteWriter w;
    WriteEpisodeLog(w, is_continuous, true, start.state(), actions, current.state(), false);
    EXPECT_EQ(w.bytes().size(), 1 + 32 + 8 + actions.size() * (is_continuous ? 12 : 1) + 32 + 1);
    ByteReader r(w.bytes(), "log");
    const EpisodeLog<3> log = ReadEpisodeLog<3>(r, is_continuous, 5);
    r.ExpectEnd();
    EXPECT_TRUE(log.started);
    EXPECT_EQ(log.start, start.state());
    EXPECT_EQ(log.current, current.state());
    EXPECT_FALSE(log.needs_reset);
    EXPECT_EQ(log.actions, actions);
  }
  auto message = [&](bool is_continuous, int num_actions, const std::function<void(ByteWriter&)>& write) {
    ByteWriter w;
    write(w);
    ByteReader r(w.bytes(), "log");
    try {
      ReadEpisodeLog<3>(r, is_continuous, num_actions);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  // an index outside the action set
  EXPECT_NE(message(false, 4, [&](ByteWriter& w) {
              WriteEpisodeLog(w, false, true, start.state(), discrete, current.state(), false);
            }).find("action 0 is 4, outside 0..3"),
            std::string::npos);
  // a non-finite continuous action
  EXPECT_NE(message(true, 5, [&](ByteWriter& w) {
              auto bad = continuous;
              bad[1][2] = std::numeric_limits<float>::quiet_NaN();
              WriteEpisodeLog(w, true, true, start.state(), bad, current.state(), false);
            }).find("action 1 is not finite"),
            std::string::npos);
  // actions logged although no episode was started
  EXPECT_NE(message(true, 5, [&](ByteWriter& w) {
              WriteEpisodeLog(w, true, false, start.state(), continuous, current.state(), true);
            }).find("no episode was started but 2 actions are logged"),
            std::string::npos);
  // a count the remaining bytes cannot hold
  EXPECT_NE(message(true, 5, [&](ByteWriter& w) {
              w.WriteBool(true);
              WriteRng(w, start);
              w.WriteU64(1'000'000);
            }).find("action count 1000000 exceeds the bytes left"),
            std::string::npos);
}

}  // namespace
}  // namespace asyncrl::env
