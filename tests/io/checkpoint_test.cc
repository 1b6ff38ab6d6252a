#include "asyncrl/io/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "asyncrl/io/run_dir.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"
#include "io/io_test_util.h"

namespace asyncrl::io {
namespace {

namespace fs = std::filesystem;

Checkpoint Sample(int64_t steps = 1234) {
  Checkpoint c;
  c.header.config_yaml = "algo: a3c\nenv:\n  id: CartPole-v1\n";
  c.header.algo = "a3c";
  c.header.env_id = "CartPole-v1";
  c.header.model_signature = "mlp[linear 4->8] policy_value(2) params=67";
  c.header.num_params = 67;
  c.header.global_steps = steps;
  c.header.updates = 99;
  c.header.episodes = 7;
  c.header.wall_s = 1.5;
  c.header.threads = 2;
  c.header.metrics_rows = 3;
  c.header.episode_rows = 7;
  c.sections.emplace_back("params", std::vector<uint8_t>(67 * 4, 0x11));
  c.sections.emplace_back("worker/0", std::vector<uint8_t>{1, 2, 3});
  c.sections.emplace_back("worker/1", std::vector<uint8_t>{});
  return c;
}

std::string ErrorOf(std::span<const uint8_t> bytes) {
  try {
    DecodeCheckpoint(bytes, "ckpt.bin");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Checkpoint, RoundTripKeepsEveryField) {
  const Checkpoint c = Sample();
  const std::vector<uint8_t> bytes = EncodeCheckpoint(c);
  const Checkpoint d = DecodeCheckpoint(bytes, "x");
  EXPECT_EQ(d.header.config_yaml, c.header.config_yaml);
  EXPECT_EQ(d.header.model_signature, c.header.model_signature);
  EXPECT_EQ(d.header.global_steps, 1234);
  EXPECT_EQ(d.header.updates, 99);
  EXPECT_EQ(d.header.wall_s, 1.5);
  EXPECT_EQ(d.header.threads, 2);
  EXPECT_EQ(d.header.episode_rows, 7);
  ASSERT_EQ(d.sections.size(), 3u);
  EXPECT_EQ(d.Section("worker/0", "x"), (std::vector<uint8_t>{1, 2, 3}));
  EXPECT_TRUE(d.Section("worker/1", "x").empty());
  EXPECT_THROW(d.Section("worker/2", "x"), InputError);
}

TEST(Checkpoint, EveryKindOfDamageIsNamed) {
  const std::vector<uint8_t> good = EncodeCheckpoint(Sample());
  EXPECT_EQ(ErrorOf(std::span(good).first(good.size() - 1)).find("ckpt.bin"), 0u);  // truncated
  EXPECT_NE(ErrorOf(std::span(good).first(5)).find("too short"), std::string::npos);
  std::vector<uint8_t> magic = good;
  magic[0] = 'X';
  EXPECT_NE(ErrorOf(magic).find("wrong magic"), std::string::npos);
  std::vector<uint8_t> newer = good;
  newer[8] = 2;  // the format version follows the 8-byte magic
  EXPECT_NE(ErrorOf(newer).find("newer asyncrl (format 2"), std::string::npos) << ErrorOf(newer);
  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() - 70] ^= 0x20;  // inside the params payload
  EXPECT_NE(ErrorOf(flipped).find("fails its CRC-32"), std::string::npos) << ErrorOf(flipped);
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_NE(ErrorOf(longer).find("ckpt.bin"), std::string::npos);
}

TEST(Checkpoint, HugeLengthsAreRejectedBeforeAllocating) {
  std::vector<uint8_t> bytes = EncodeCheckpoint(Sample());
  // the first section's name length (u64 after magic, version, count): claim 2^62
  for (int i = 0; i < 8; ++i) bytes[16 + i] = i == 7 ? 0x40 : 0;
  EXPECT_NE(ErrorOf(bytes).find("implausible section name length"), std::string::npos) << ErrorOf(bytes);
}

// Mutates valid checkpoints many times (run under AddressSanitizer by scripts/test.sh):
// every outcome must be a clean decode or an InputError, never a crash or a leak.
TEST(CheckpointFuzz, RandomMutationsNeverCrash) {
  const char* env = std::getenv("ASYNCRL_FUZZ_ITERATIONS");
  const int iterations = env != nullptr ? std::atoi(env) : 10000;
  const uint64_t seed = 20261213;
  SCOPED_TRACE(::testing::Message() << "seed " << seed << ", " << iterations << " iterations");
  Rng rng(seed);
  const std::vector<uint8_t> good = EncodeCheckpoint(Sample());
  int rejected = 0;
  for (int it = 0; it < iterations; ++it) {
    std::vector<uint8_t> b = good;
    const int edits = 1 + static_cast<int>(rng.Below(4));
    for (int e = 0; e < edits; ++e) {
      switch (rng.Below(4)) {
        case 0: b[rng.Below(b.size())] ^= static_cast<uint8_t>(1u << rng.Below(8)); break;
        case 1: b[rng.Below(b.size())] = static_cast<uint8_t>(rng.Below(256)); break;
        case 2: b.resize(rng.Below(b.size() + 1)); break;
        default: b.insert(b.begin() + static_cast<long>(rng.Below(b.size() + 1)), static_cast<uint8_t>(rng.Below(256)));
      }
      if (b.empty()) break;
    }
    try {
      DecodeCheckpoint(b, "fuzz");
    } catch (const InputError&) {
      ++rejected;
    }
  }
  EXPECT_GT(rejected, iterations * 9 / 10);  // almost every mutation is caught (CRCs)
}

TEST(CheckpointFiles, TheFileWrittenInPiecesIsTheEncodedCheckpoint) {
  // WriteCheckpointFile streams the sections from where they are held; its bytes must be
  // exactly EncodeCheckpoint's, which the reader and the format document describe
  const fs::path dir = fs::temp_directory_path() / ("asyncrl-ckpt-pieces-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const Checkpoint c = Sample(1234);
  const std::string path = WriteCheckpointFile(dir.string(), c, 3);
  const std::string on_disk = ReadFile(path);
  const std::vector<uint8_t> encoded = EncodeCheckpoint(c);
  ASSERT_EQ(on_disk.size(), encoded.size());
  EXPECT_TRUE(std::equal(encoded.begin(), encoded.end(), reinterpret_cast<const uint8_t*>(on_disk.data())));
  EXPECT_EQ(ReadCheckpointFile(path).header.global_steps, 1234);
  fs::remove_all(dir);
}

TEST(CheckpointFiles, KeepsTheNewestKAndFallsBackPastADamagedLatest) {
  const fs::path dir = fs::temp_directory_path() / ("asyncrl-ckpt-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (int64_t steps : {100, 200, 300, 400}) WriteCheckpointFile(dir.string(), Sample(steps), 3);
  const auto list = ListCheckpoints(dir.string());
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(fs::path(list[0]).filename(), "ckpt-400.bin");
  EXPECT_EQ(fs::path(list[2]).filename(), "ckpt-200.bin");
  EXPECT_EQ(ReadFile((dir / "latest").string()), "ckpt-400.bin\n");
  // damage the newest: the loader says so and takes the previous one
  {
    std::fstream f(dir / "ckpt-400.bin", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(-10, std::ios::end);
    f.put('\x7f');
  }
  std::string loaded;
  std::vector<std::string> skipped;
  const Checkpoint c = LoadNewestCheckpoint(dir.string(), &loaded, &skipped);
  EXPECT_EQ(c.header.global_steps, 300);
  EXPECT_EQ(fs::path(loaded).filename(), "ckpt-300.bin");
  ASSERT_EQ(skipped.size(), 1u);
  EXPECT_NE(skipped[0].find("ckpt-400.bin"), std::string::npos) << skipped[0];
  fs::remove_all(dir);
  EXPECT_THROW(LoadNewestCheckpoint(dir.string(), nullptr, nullptr), InputError);
}

struct CheckpointFaultCase {
  std::string glob;  // the file that fails: the checkpoint or `latest`
  int error;
  fault::Op op;
};

class CheckpointFault : public ::testing::TestWithParam<CheckpointFaultCase> {};

// A checkpoint that cannot be written: one IoError naming the file that failed, nothing
// under the new checkpoint's name, no temporary, and `latest` still naming the previous
// checkpoint, which loads.
TEST_P(CheckpointFault, LatestKeepsNamingThePreviousIntactCheckpoint) {
  const fs::path dir = testing::ScratchDir("ckptfault");
  const CheckpointFaultCase& c = GetParam();
  WriteCheckpointFile(dir.string(), Sample(100), 3);
  {
    const fault::Scoped faults({.path_glob = c.glob, .error = c.error, .op = c.op});
    const std::string failing = (dir / (c.glob == "latest" ? "latest" : "ckpt-200.bin")).string();
    try {
      WriteCheckpointFile(dir.string(), Sample(200), 3);
      FAIL() << "expected IoError";
    } catch (const IoError& e) {
      EXPECT_EQ(std::string(e.what()), testing::WriteError(failing, c.error));
      EXPECT_EQ(e.path(), failing);
      EXPECT_EQ(e.error_number(), c.error);
    }
  }
  EXPECT_EQ(testing::Names(dir), (std::vector<std::string>{"ckpt-100.bin", "latest"}));
  EXPECT_EQ(testing::Slurp(dir / "latest"), "ckpt-100.bin\n");
  std::string loaded;
  std::vector<std::string> skipped;
  const Checkpoint back = LoadNewestCheckpoint(dir.string(), &loaded, &skipped);
  EXPECT_EQ(loaded, (dir / "ckpt-100.bin").string());
  EXPECT_TRUE(skipped.empty());
  EXPECT_EQ(back.header.global_steps, 100);
  // with the fault gone the next checkpoint is written as if nothing had happened
  WriteCheckpointFile(dir.string(), Sample(300), 3);
  EXPECT_EQ(testing::Slurp(dir / "latest"), "ckpt-300.bin\n");
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(
    EveryFileAndStage, CheckpointFault,
    ::testing::Values(CheckpointFaultCase{"ckpt-*.bin", ENOSPC, fault::Op::kWrite},
                      CheckpointFaultCase{"ckpt-*.bin", EIO, fault::Op::kWrite},
                      CheckpointFaultCase{"ckpt-*.bin", EFBIG, fault::Op::kWrite},
                      CheckpointFaultCase{"ckpt-*.bin", EIO, fault::Op::kSync},
                      CheckpointFaultCase{"ckpt-*.bin", EIO, fault::Op::kRename},
                      CheckpointFaultCase{"latest", ENOSPC, fault::Op::kWrite},
                      CheckpointFaultCase{"latest", EIO, fault::Op::kRename}),
    [](const auto& info) {
      return std::string(info.param.glob == "latest" ? "latest" : "ckpt") + "_" +
             testing::OpName(info.param.op) + "_" + std::to_string(info.param.error);
    });

// the disk-full case itself, without a disk: a file size limit between the first and the
// second checkpoint's size (real EFBIG from the kernel, not an injected one)
TEST(CheckpointFiles, AFileSizeLimitFailsTheBigCheckpointAndKeepsTheSmallOne) {
  const fs::path dir = testing::ScratchDir("ckptfsize");
  const std::string failure = testing::InChild({.file_size = 64 * 1024}, [&]() -> std::string {
    WriteCheckpointFile(dir.string(), Sample(100), 3);
    Checkpoint big = Sample(200);
    big.sections.emplace_back("replay", std::vector<uint8_t>(1 << 20, 0x5a));
    try {
      WriteCheckpointFile(dir.string(), big, 3);
    } catch (const IoError& e) {
      const std::string expected = testing::WriteError((dir / "ckpt-200.bin").string(), EFBIG);
      return e.what() == expected ? "" : std::string("wrong message: ") + e.what();
    }
    return "no IoError";
  });
  EXPECT_EQ(failure, "");
  EXPECT_EQ(testing::Names(dir), (std::vector<std::string>{"ckpt-100.bin", "latest"}));
  EXPECT_EQ(ReadCheckpointFile((dir / "ckpt-100.bin").string()).header.global_steps, 100);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace asyncrl::io
