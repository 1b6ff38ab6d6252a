#include "asyncrl/io/checkpoint.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "asyncrl/io/run_dir.h"
#include "asyncrl/util/crc32.h"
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

// A sample whose worker section holds frame-like bytes that compress (a replay's).
Checkpoint WithReplay(int64_t steps = 1234) {
  Checkpoint c = Sample(steps);
  std::vector<uint8_t> frames(20000);
  for (size_t i = 0; i < frames.size(); ++i) frames[i] = static_cast<uint8_t>((i / 50) % 7 * 30 + (i % 13 == 0));
  c.sections.emplace_back("worker/2", std::move(frames));
  return c;
}

// Where each section's head starts in a format-2 file (the offset of its name length).
std::vector<size_t> SectionHeads(const std::vector<uint8_t>& b) {
  const auto u64 = [&](size_t at) {
    uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<uint64_t>(b[at + i]) << (8 * i);
    return v;
  };
  std::vector<size_t> heads;
  size_t at = 16;
  while (at + 8 <= b.size()) {
    heads.push_back(at);
    const uint64_t name = u64(at);
    if (at + 8 + name + 1 + 16 + 4 > b.size()) break;
    const size_t stored_at = at + 8 + name + 1;
    at = stored_at + 16 + 4 + u64(stored_at);
  }
  return heads;
}

// Rewrites every section's CRC over the bytes that follow its head, where the lengths fit:
// damage then reaches the decompressors instead of stopping at the CRC.
void RefreshCrcs(std::vector<uint8_t>& b) {
  for (size_t head : SectionHeads(b)) {
    uint64_t name = 0, stored = 0;
    for (int i = 0; i < 8; ++i) name |= static_cast<uint64_t>(b[head + i]) << (8 * i);
    if (name > 256 || head + 8 + name + 21 > b.size()) return;
    const size_t stored_at = head + 8 + name + 1;
    for (int i = 0; i < 8; ++i) stored |= static_cast<uint64_t>(b[stored_at + i]) << (8 * i);
    const size_t crc_at = stored_at + 16;
    if (stored > b.size() - crc_at - 4) return;
    const uint32_t crc = Crc32(b.data() + crc_at + 4, stored);
    for (int i = 0; i < 4; ++i) b[crc_at + i] = static_cast<uint8_t>(crc >> (8 * i));
  }
}

void PutU64(std::vector<uint8_t>& b, size_t at, uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = static_cast<uint8_t>(v >> (8 * i));
}

std::vector<uint8_t> Bytes(const std::string& s) { return {s.begin(), s.end()}; }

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
  newer[8] = kCheckpointFormat + 1;  // the format version follows the 8-byte magic
  EXPECT_NE(ErrorOf(newer).find("newer asyncrl (format 3"), std::string::npos) << ErrorOf(newer);
  std::vector<uint8_t> flipped = good;
  flipped[flipped.size() - 100] ^= 0x20;  // inside the params payload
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
  // raw, and with the worker sections compressed by each codec
  CheckpointWriteOptions zlib;
  zlib.compression = "zlib";
  const std::vector<std::vector<uint8_t>> goods = {EncodeCheckpoint(Sample()), EncodeCheckpoint(WithReplay()),
                                                   EncodeCheckpoint(WithReplay(), zlib)};
  int rejected = 0, past_crc = 0;
  for (int it = 0; it < iterations; ++it) {
    const std::vector<uint8_t>& good = goods[it % goods.size()];
    std::vector<uint8_t> b = good;
    const int edits = 1 + static_cast<int>(rng.Below(4));
    for (int e = 0; e < edits; ++e) {
      switch (rng.Below(4)) {
        case 0:
          b[rng.Below(b.size())] ^= static_cast<uint8_t>(1u << rng.Below(8));
          break;
        case 1:
          b[rng.Below(b.size())] = static_cast<uint8_t>(rng.Below(256));
          break;
        case 2:
          b.resize(rng.Below(b.size() + 1));
          break;
        default:
          b.insert(b.begin() + static_cast<long>(rng.Below(b.size() + 1)), static_cast<uint8_t>(rng.Below(256)));
      }
      if (b.empty()) break;
    }
    // half the time the CRCs are made to match again: the lengths, codecs and compressed
    // streams behind them must stand on their own
    const bool refreshed = it % 2 == 1;
    if (refreshed) RefreshCrcs(b);
    try {
      DecodeCheckpoint(b, "fuzz");
    } catch (const InputError& e) {
      ++rejected;
      if (refreshed && std::string(e.what()).find("CRC") == std::string::npos) ++past_crc;
    }
  }
  EXPECT_GT(rejected, iterations * 8 / 10);  // almost every mutation is caught
  EXPECT_GT(past_crc, iterations / 10);      // and many of them past a matching CRC
}

TEST(Checkpoint, AFormat1FileLoadsAndReencodesToTheSameBytes) {
  // tests/io/data/ckpt-v1-dqn.bin: a DQN CartPole checkpoint (2 workers with replays)
  // written by the format-1 build, before CRC-32 came from zlib. Its every CRC must still
  // verify, and written again as format 1 it must be the same bytes.
  const std::string path = std::string(ASYNCRL_SOURCE_DIR) + "/tests/io/data/ckpt-v1-dqn.bin";
  const std::vector<uint8_t> golden = Bytes(ReadFile(path));
  const Checkpoint c = DecodeCheckpoint(golden, path);
  EXPECT_EQ(c.format, 1u);
  EXPECT_EQ(c.header.algo, "dqn");
  EXPECT_EQ(c.header.global_steps, 1501);
  EXPECT_EQ(c.header.provenance, Provenance{});  // not recorded
  ASSERT_TRUE(c.Has("worker/1"));
  CheckpointWriteOptions v1;
  v1.format = 1;
  EXPECT_EQ(EncodeCheckpoint(c, v1), golden);
  // and written as format 2 it reads back the same
  const Checkpoint again = DecodeCheckpoint(EncodeCheckpoint(c), "v2");
  EXPECT_EQ(again.format, kCheckpointFormat);
  EXPECT_EQ(again.sections, c.sections);
}

TEST(Checkpoint, TheHeaderRecordsTheProvenance) {
  Checkpoint c = Sample();
  EXPECT_EQ(c.header.provenance, ThisBuild());  // a new checkpoint is this build's
  c.header.provenance.git_commit = "0123456789abcdef0123456789abcdef01234567";
  c.header.provenance.git_dirty = true;
  c.header.provenance.cpu_model = "Some CPU @ 2.0GHz";
  c.header.provenance.nproc = 48;
  const Checkpoint d = DecodeCheckpoint(EncodeCheckpoint(c), "x");
  EXPECT_EQ(d.header.provenance, c.header.provenance);
}

TEST(Checkpoint, CompressionStoresWorkerSectionsSmallerAndReadsThemBackExactly) {
  const Checkpoint c = WithReplay();
  const size_t raw_size = EncodeCheckpoint(c, CheckpointWriteOptions{.compression = "none"}).size();
  for (const std::string compression : {"auto", "zstd", "zlib", "none"}) {
    CheckpointWriteOptions o;
    o.compression = compression;
    const std::vector<uint8_t> bytes = EncodeCheckpoint(c, o);
    const Checkpoint d = DecodeCheckpoint(bytes, compression);
    ASSERT_EQ(d.sections, c.sections) << compression;
    ASSERT_EQ(d.storage.size(), c.sections.size());
    const Codec replay = d.storage[3].codec;  // worker/2
    EXPECT_EQ(replay, compression == "none" ? Codec::kRaw : compression == "zlib" ? Codec::kZlib : Codec::kZstd);
    EXPECT_EQ(d.storage[1].codec, Codec::kRaw) << "worker/0 (3 bytes) does not shrink: stored raw";
    // params (all 0x11 here) stay raw under auto, compressed when a codec is named
    EXPECT_EQ(d.storage[0].codec == Codec::kRaw, compression == "auto" || compression == "none") << compression;
    if (compression != "none") {
      EXPECT_LT(bytes.size() * 2, raw_size) << compression;
    }
  }
  EXPECT_THROW(EncodeCheckpoint(c, CheckpointWriteOptions{.compression = "lz4"}), InputError);
}

TEST(Checkpoint, CompressedSectionLengthsAreCheckedBeforeAllocating) {
  for (const std::string compression : {"zstd", "zlib"}) {
    CheckpointWriteOptions o;
    o.compression = compression;
    const std::vector<uint8_t> good = EncodeCheckpoint(WithReplay(), o);
    const std::vector<size_t> heads = SectionHeads(good);
    ASSERT_EQ(heads.size(), 5u);
    const size_t replay = heads[4];          // worker/2
    const size_t codec_at = replay + 8 + 8;  // "worker/2" is 8 bytes
    ASSERT_EQ(good[codec_at], compression == "zstd" ? 1 : 2);
    const size_t raw_at = codec_at + 1 + 8;
    const auto error_with_raw = [&](uint64_t raw) {
      std::vector<uint8_t> b = good;
      PutU64(b, raw_at, raw);
      return ErrorOf(b);
    };
    // 2^62 bytes claimed: refused from the lengths alone (under ASan a try to allocate it aborts)
    EXPECT_NE(error_with_raw(uint64_t{1} << 62).find("claims"), std::string::npos) << error_with_raw(uint64_t{1} << 62);
    EXPECT_NE(error_with_raw(20001).find("section 'worker/2'"), std::string::npos) << error_with_raw(20001);
    EXPECT_NE(error_with_raw(19999).find("section 'worker/2'"), std::string::npos) << error_with_raw(19999);
    std::vector<uint8_t> unknown = good;
    unknown[codec_at] = 9;
    EXPECT_NE(ErrorOf(unknown).find("unknown codec 9"), std::string::npos) << ErrorOf(unknown);
    // a raw section that claims another raw length
    std::vector<uint8_t> raw = good;
    raw[codec_at] = 0;
    EXPECT_NE(ErrorOf(raw).find("raw section 'worker/2'"), std::string::npos) << ErrorOf(raw);
    // damage inside the compressed bytes with a CRC to match: the codec's own check
    std::vector<uint8_t> inside = good;
    inside[inside.size() - 10] ^= 0x08;
    RefreshCrcs(inside);
    EXPECT_NE(ErrorOf(inside).find("section 'worker/2'"), std::string::npos) << ErrorOf(inside);
  }
}

TEST(CheckpointFiles, TheFileWrittenInPiecesIsTheEncodedCheckpoint) {
  // WriteCheckpointFile streams the sections from where they are held; its bytes must be
  // exactly EncodeCheckpoint's, which the reader and the format document describe
  const fs::path dir = fs::temp_directory_path() / ("asyncrl-ckpt-pieces-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  for (const std::string compression : {"auto", "zlib", "none"}) {
    const Checkpoint c = WithReplay(1234);
    CheckpointWriteOptions o;
    o.compression = compression;
    const std::string path = WriteCheckpointFile(dir.string(), c, 3, o);
    const std::string on_disk = ReadFile(path);
    const std::vector<uint8_t> encoded = EncodeCheckpoint(c, o);
    ASSERT_EQ(on_disk.size(), encoded.size()) << compression;
    EXPECT_TRUE(std::equal(encoded.begin(), encoded.end(), reinterpret_cast<const uint8_t*>(on_disk.data())));
    const Checkpoint back = ReadCheckpointFile(path);
    EXPECT_EQ(back.header.global_steps, 1234);
    EXPECT_EQ(back.sections, c.sections);
  }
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
