// Lossless compression of byte blocks (checkpoint sections): zstd (libzstd) or zlib.
//
// Compressed blocks carry their own integrity check (zstd: the frame's content checksum;
// zlib: the stream's Adler-32), and Decompress trusts no length: the size the caller
// expects is checked against the most the codec can expand the input to before anything is
// allocated, and the output must be exactly that size.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace asyncrl {

// The value is the codec's byte in checkpoint files: do not renumber.
enum class Codec : uint8_t { kRaw = 0, kZstd = 1, kZlib = 2 };

// "raw", "zstd", "zlib"
const char* CodecName(Codec codec);

// The level each codec runs at unless told otherwise (fast levels: a checkpoint of
// gigabytes of replay must not take minutes; docs/BENCHMARKS.md has the measurement).
int DefaultLevel(Codec codec);

// Compresses data. threads > 1 lets zstd compress blocks of one input on that many threads
// (the bytes may differ from a one-thread run's; they decode the same); zlib ignores it.
// kRaw returns a copy.
std::vector<uint8_t> Compress(Codec codec, std::span<const uint8_t> data, int level, int threads = 1);

// The largest output stored bytes of this codec can decode to (the format's maximum
// expansion ratio, with a margin); kRaw: stored itself.
uint64_t MaxDecompressedSize(Codec codec, uint64_t stored);

// Decompresses a block that must decode to exactly raw_size bytes. Throws InputError
// "<what>: <reason>" for a raw_size the input cannot hold, a damaged stream, a failed
// checksum or any other output size.
std::vector<uint8_t> Decompress(Codec codec, std::span<const uint8_t> stored, uint64_t raw_size,
                                const std::string& what);

}  // namespace asyncrl
