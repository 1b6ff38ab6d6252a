#include "asyncrl/util/compress.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <limits>
#include <memory>

#include "asyncrl/util/error.h"

namespace asyncrl {
namespace {

// zlib counts in uInt: feed it at most this much at a time
constexpr uint64_t kZlibChunk = uint64_t{1} << 30;

// Grows out (the bytes written so far: `used`) so that at least `want` more fit; doubling,
// so a well-compressed input never touches memory near its raw size.
void Reserve(std::vector<uint8_t>& out, size_t used, size_t want) {
  if (out.size() - used >= want) return;
  out.resize(std::max(used + want, out.size() * 2));
}

std::vector<uint8_t> CompressZstd(std::span<const uint8_t> data, int level, int threads) {
  std::unique_ptr<ZSTD_CCtx, size_t (*)(ZSTD_CCtx*)> cctx(ZSTD_createCCtx(), ZSTD_freeCCtx);
  if (!cctx) throw std::bad_alloc();
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 1);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_contentSizeFlag, 1);
  // a libzstd built without threads refuses this and compresses on the calling thread
  if (threads > 1) ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_nbWorkers, threads);
  ZSTD_CCtx_setPledgedSrcSize(cctx.get(), data.size());
  std::vector<uint8_t> out(std::min<size_t>(ZSTD_compressBound(data.size()), (size_t{1} << 20) + data.size() / 8));
  ZSTD_inBuffer in{data.data(), data.size(), 0};
  size_t used = 0;
  for (;;) {
    Reserve(out, used, ZSTD_CStreamOutSize());
    ZSTD_outBuffer o{out.data() + used, out.size() - used, 0};
    const size_t left = ZSTD_compressStream2(cctx.get(), &o, &in, ZSTD_e_end);
    if (ZSTD_isError(left)) throw InternalError(std::string("zstd: ") + ZSTD_getErrorName(left));
    used += o.pos;
    if (left == 0) break;
  }
  out.resize(used);
  return out;
}

std::vector<uint8_t> CompressZlib(std::span<const uint8_t> data, int level) {
  z_stream z{};
  if (deflateInit(&z, level) != Z_OK) throw InternalError("zlib: deflateInit failed");
  std::vector<uint8_t> out((size_t{1} << 20) + data.size() / 8);
  size_t used = 0, consumed = 0;
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    Reserve(out, used, size_t{1} << 20);
    const uint64_t in_now = std::min<uint64_t>(data.size() - consumed, kZlibChunk);
    const uint64_t out_now = std::min<uint64_t>(out.size() - used, kZlibChunk);
    z.next_in = const_cast<Bytef*>(data.data() + consumed);
    z.avail_in = static_cast<uInt>(in_now);
    z.next_out = out.data() + used;
    z.avail_out = static_cast<uInt>(out_now);
    const bool last = consumed + in_now == data.size();
    rc = deflate(&z, last ? Z_FINISH : Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
      deflateEnd(&z);
      throw InternalError("zlib: deflate failed");
    }
    consumed += in_now - z.avail_in;
    used += out_now - z.avail_out;
  }
  deflateEnd(&z);
  out.resize(used);
  return out;
}

std::vector<uint8_t> DecompressZstd(std::span<const uint8_t> stored, uint64_t raw_size, const std::string& what) {
  // exactly one frame, spanning the block, that says it holds raw_size bytes
  const size_t frame = ZSTD_findFrameCompressedSize(stored.data(), stored.size());
  if (ZSTD_isError(frame) || frame != stored.size()) throw InputError(what + ": not one zstd frame");
  const unsigned long long content = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (content != raw_size) {
    throw InputError(Format(what, ": the zstd frame holds ", content, " bytes, the section says ", raw_size));
  }
  std::vector<uint8_t> out(raw_size);
  const size_t got = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
  if (ZSTD_isError(got)) throw InputError(what + ": zstd: " + ZSTD_getErrorName(got));
  if (got != raw_size) throw InputError(Format(what, ": decompressed to ", got, " bytes, expected ", raw_size));
  return out;
}

std::vector<uint8_t> DecompressZlib(std::span<const uint8_t> stored, uint64_t raw_size, const std::string& what) {
  std::vector<uint8_t> out(raw_size);
  uint8_t none = 0;  // inflate refuses a null output pointer, even for no output
  uint8_t* const base = raw_size > 0 ? out.data() : &none;
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw InternalError("zlib: inflateInit failed");
  uint64_t consumed = 0, produced = 0;
  int rc = Z_OK;
  while (rc == Z_OK) {
    const uint64_t in_now = std::min<uint64_t>(stored.size() - consumed, kZlibChunk);
    const uint64_t out_now = std::min<uint64_t>(raw_size - produced, kZlibChunk);
    z.next_in = const_cast<Bytef*>(stored.data() + consumed);
    z.avail_in = static_cast<uInt>(in_now);
    z.next_out = base + produced;
    z.avail_out = static_cast<uInt>(out_now);
    rc = inflate(&z, Z_NO_FLUSH);
    consumed += in_now - z.avail_in;
    produced += out_now - z.avail_out;
    // no progress possible: the input ended early or the output is full before the end
    if (rc == Z_OK && z.avail_in == in_now && z.avail_out == out_now) rc = Z_BUF_ERROR;
  }
  const char* msg = z.msg;
  inflateEnd(&z);
  if (rc != Z_STREAM_END) {
    throw InputError(what + ": zlib: " +
                     (msg != nullptr      ? msg
                      : rc == Z_BUF_ERROR ? "truncated or longer than the section says"
                                          : "damaged stream"));
  }
  if (produced != raw_size || consumed != stored.size()) {
    throw InputError(Format(what, ": zlib stream of ", consumed, " of ", stored.size(), " bytes decoded to ", produced,
                            " bytes, expected ", raw_size));
  }
  return out;
}

}  // namespace

const char* CodecName(Codec codec) {
  switch (codec) {
    case Codec::kRaw:
      return "raw";
    case Codec::kZstd:
      return "zstd";
    case Codec::kZlib:
      return "zlib";
  }
  return "unknown";
}

// level 1 of both: on CarRacing replays zstd 3 and zlib 6 took 1.2x-4x as long for at
// most 15% less (docs/BENCHMARKS.md, "Compressed checkpoints")
int DefaultLevel(Codec) { return 1; }

std::vector<uint8_t> Compress(Codec codec, std::span<const uint8_t> data, int level, int threads) {
  switch (codec) {
    case Codec::kZstd:
      return CompressZstd(data, level, threads);
    case Codec::kZlib:
      return CompressZlib(data, level);
    case Codec::kRaw:
      break;
  }
  return {data.begin(), data.end()};
}

uint64_t MaxDecompressedSize(Codec codec, uint64_t stored) {
  // the formats' limits: a zstd RLE block turns 4 bytes into 128 KiB (32768:1), deflate
  // reaches 1032:1; doubled, so no valid block is refused
  uint64_t ratio = 1;
  if (codec == Codec::kZstd) ratio = 65536;
  if (codec == Codec::kZlib) ratio = 2064;
  if (stored > std::numeric_limits<uint64_t>::max() / ratio) return std::numeric_limits<uint64_t>::max();
  return stored * ratio;
}

std::vector<uint8_t> Decompress(Codec codec, std::span<const uint8_t> stored, uint64_t raw_size,
                                const std::string& what) {
  if (raw_size > MaxDecompressedSize(codec, stored.size())) {
    throw InputError(Format(what, ": ", stored.size(), " bytes of ", CodecName(codec), " cannot hold the ", raw_size,
                            " bytes it claims"));
  }
  switch (codec) {
    case Codec::kZstd:
      return DecompressZstd(stored, raw_size, what);
    case Codec::kZlib:
      return DecompressZlib(stored, raw_size, what);
    case Codec::kRaw:
      break;
  }
  if (raw_size != stored.size())
    throw InputError(Format(what, ": raw section of ", stored.size(), " bytes claims ", raw_size));
  return {stored.begin(), stored.end()};
}

}  // namespace asyncrl
