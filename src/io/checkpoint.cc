#include "asyncrl/io/checkpoint.h"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "asyncrl/io/run_dir.h"
#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/crc32.h"
#include "asyncrl/util/error.h"

namespace fs = std::filesystem;

namespace asyncrl::io {
namespace {

constexpr char kMagic[8] = {'A', 'S', 'Y', 'N', 'C', 'R', 'L', 0x1a};
constexpr uint32_t kMaxSections = 1u << 16;
constexpr uint64_t kMaxNameLength = 256;
constexpr uint64_t kMaxFileBytes = uint64_t{64} << 30;  // 64 GiB: far above any real run
// all sections decompressed: the same bound (a run's raw state, before compression)
constexpr uint64_t kMaxRawBytes = kMaxFileBytes;

void WriteProvenance(ByteWriter& w, const Provenance& p) {
  w.WriteString(p.version);
  w.WriteString(p.git_commit);
  w.WriteBool(p.git_dirty);
  w.WriteString(p.compiler);
  w.WriteString(p.compiler_flags);
  w.WriteString(p.cpu_model);
  w.WriteI32(p.nproc);
}

Provenance ReadProvenance(ByteReader& r) {
  Provenance p;
  p.version = r.ReadString();
  p.git_commit = r.ReadString();
  p.git_dirty = r.ReadBool();
  p.compiler = r.ReadString();
  p.compiler_flags = r.ReadString();
  p.cpu_model = r.ReadString();
  p.nproc = r.ReadI32();
  if (p.nproc < 0 || p.nproc > (1 << 20)) r.Fail(Format("implausible core count ", p.nproc));
  return p;
}

void WriteHeader(ByteWriter& w, const CheckpointHeader& h, uint32_t format) {
  w.WriteString(h.config_yaml);
  w.WriteString(h.algo);
  w.WriteString(h.env_id);
  w.WriteString(h.model_signature);
  w.WriteU64(h.num_params);
  w.WriteI64(h.global_steps);
  w.WriteI64(h.updates);
  w.WriteI64(h.episodes);
  w.WriteF64(h.wall_s);
  w.WriteI32(h.threads);
  w.WriteI64(h.metrics_rows);
  w.WriteI64(h.episode_rows);
  if (format >= 2) WriteProvenance(w, h.provenance);
}

CheckpointHeader ReadHeader(ByteReader& r, uint32_t format) {
  CheckpointHeader h;
  h.config_yaml = r.ReadString();
  h.algo = r.ReadString();
  h.env_id = r.ReadString();
  h.model_signature = r.ReadString();
  h.num_params = r.ReadU64();
  h.global_steps = r.ReadI64();
  h.updates = r.ReadI64();
  h.episodes = r.ReadI64();
  h.wall_s = r.ReadF64();
  h.threads = r.ReadI32();
  h.metrics_rows = r.ReadI64();
  h.episode_rows = r.ReadI64();
  h.provenance = format >= 2 ? ReadProvenance(r) : Provenance{};
  r.ExpectEnd();
  if (h.global_steps < 0 || h.updates < 0 || h.episodes < 0 || h.threads < 1 || h.threads > 1024 ||
      h.metrics_rows < 0 || h.episode_rows < 0 || !(h.wall_s >= 0.0) || h.num_params == 0) {
    r.Fail("header counters out of range");
  }
  return h;
}

// A section as it goes into the file: its stored bytes (the payload itself, or its
// compressed form) and how to decode them.
struct StoredSection {
  Codec codec = Codec::kRaw;
  uint64_t raw_bytes = 0;
  std::vector<uint8_t> compressed;  // empty when raw
  std::span<const uint8_t> bytes;   // what goes to the file
};

// A section's head; the stored bytes follow it. Format 1: name, length, CRC-32. Format 2:
// name, codec, stored length, raw length, CRC-32 of the stored bytes.
void AddSectionHead(ByteWriter& w, const std::string& name, const StoredSection& s, uint32_t format) {
  w.WriteString(name);
  if (format >= 2) w.WriteU8(static_cast<uint8_t>(s.codec));
  w.WriteU64(s.bytes.size());
  if (format >= 2) w.WriteU64(s.raw_bytes);
  w.WriteU32(Crc32(s.bytes.data(), s.bytes.size()));
}

StoredSection Raw(std::span<const uint8_t> payload) { return {Codec::kRaw, payload.size(), {}, payload}; }

// The codec options ask for section `name`, before seeing whether it gets smaller.
Codec ChosenCodec(const std::string& name, const CheckpointWriteOptions& o) {
  if (o.format < 2 || o.compression == "none") return Codec::kRaw;
  if (o.compression == "zstd") return Codec::kZstd;
  if (o.compression == "zlib") return Codec::kZlib;
  if (o.compression == "auto") return name.rfind("worker/", 0) == 0 ? Codec::kZstd : Codec::kRaw;
  throw InputError("checkpoint.compression: '" + o.compression + "' is not one of auto, none, zstd, zlib");
}

// Every section as stored: compressed where the options say and it pays, one section after
// another, each on the options' threads (zstd splits one section into blocks; so a single
// large replay uses every core).
std::vector<StoredSection> StoreSections(const Checkpoint& c, const CheckpointWriteOptions& o) {
  const int threads = o.threads > 0 ? o.threads : std::max(1, ThisBuild().nproc);
  std::vector<StoredSection> stored;
  stored.reserve(c.sections.size());
  for (const auto& [name, payload] : c.sections) {
    StoredSection s = Raw(payload);
    const Codec codec = ChosenCodec(name, o);
    if (codec != Codec::kRaw && !payload.empty()) {
      std::vector<uint8_t> packed = Compress(codec, payload, o.level != 0 ? o.level : DefaultLevel(codec), threads);
      if (packed.size() < payload.size()) {
        s.codec = codec;
        s.compressed = std::move(packed);
        s.bytes = s.compressed;
      }
    }
    stored.push_back(std::move(s));
  }
  return stored;
}

// The file's bytes up to the first section's payload: magic, format, section count and
// the whole header section.
std::vector<uint8_t> EncodePreamble(const Checkpoint& c, uint32_t format) {
  ByteWriter w(64 + c.header.config_yaml.size());
  w.WriteRaw(std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(kMagic), sizeof kMagic));
  w.WriteU32(format);
  w.WriteU32(static_cast<uint32_t>(c.sections.size() + 1));
  ByteWriter header;
  WriteHeader(header, c.header, format);
  const std::vector<uint8_t> header_bytes = header.Take();
  AddSectionHead(w, "header", Raw(header_bytes), format);
  w.WriteRaw(header_bytes);
  return w.Take();
}

void CheckFormat(uint32_t format) {
  if (format < 1 || format > kCheckpointFormat) {
    throw InternalError(Format("checkpoint format ", format, " cannot be written (1..", kCheckpointFormat, ")"));
  }
}

}  // namespace

const std::vector<uint8_t>& Checkpoint::Section(const std::string& name, const std::string& what) const {
  for (const auto& s : sections) {
    if (s.first == name) return s.second;
  }
  throw InputError(what + ": section '" + name + "' is missing");
}

bool Checkpoint::Has(const std::string& name) const {
  return std::any_of(sections.begin(), sections.end(), [&](const auto& s) { return s.first == name; });
}

const std::vector<std::string>& CheckpointCompressionChoices() {
  static const std::vector<std::string> choices = {"auto", "none", "zstd", "zlib"};
  return choices;
}

std::vector<uint8_t> EncodeCheckpoint(const Checkpoint& c, const CheckpointWriteOptions& options) {
  CheckFormat(options.format);
  const std::vector<StoredSection> stored = StoreSections(c, options);
  size_t total = 64 + c.header.config_yaml.size();
  for (size_t i = 0; i < stored.size(); ++i) total += c.sections[i].first.size() + stored[i].bytes.size() + 48;
  ByteWriter w(total);
  w.WriteRaw(EncodePreamble(c, options.format));
  for (size_t i = 0; i < stored.size(); ++i) {
    AddSectionHead(w, c.sections[i].first, stored[i], options.format);
    w.WriteRaw(stored[i].bytes);
  }
  return w.Take();
}

Checkpoint DecodeCheckpoint(std::span<const uint8_t> bytes, const std::string& what) {
  ByteReader r(bytes, what);
  if (bytes.size() < sizeof kMagic + 8)
    throw InputError(what + ": too short to be a checkpoint (" + std::to_string(bytes.size()) + " bytes)");
  const auto magic = r.ReadRaw(sizeof kMagic);
  if (!std::equal(magic.begin(), magic.end(), reinterpret_cast<const uint8_t*>(kMagic))) {
    throw InputError(what + ": not an asyncrl checkpoint (wrong magic)");
  }
  const uint32_t format = r.ReadU32();
  if (format > kCheckpointFormat) {
    throw InputError(Format(what, ": written by a newer asyncrl (format ", format, "; this build reads up to ",
                            kCheckpointFormat, ")"));
  }
  if (format == 0) throw InputError(what + ": invalid format version 0");
  const uint32_t count = r.ReadU32();
  if (count == 0 || count > kMaxSections) r.Fail(Format("implausible section count ", count));
  Checkpoint c;
  c.format = format;
  uint64_t raw_total = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t name_length = r.ReadU64();
    if (name_length == 0 || name_length > kMaxNameLength)
      r.Fail(Format("implausible section name length ", name_length));
    const auto name_bytes = r.ReadRaw(name_length);
    std::string name(name_bytes.begin(), name_bytes.end());
    uint8_t codec_byte = 0;
    if (format >= 2) codec_byte = r.ReadU8();
    const uint64_t length = r.ReadU64();
    const uint64_t raw_length = format >= 2 ? r.ReadU64() : length;
    const uint32_t crc = r.ReadU32();
    if (length > r.remaining()) {
      r.Fail(Format("section '", name, "' claims ", length, " bytes but only ", r.remaining(), " remain"));
    }
    if (codec_byte > static_cast<uint8_t>(Codec::kZlib))
      r.Fail(Format("section '", name, "' has unknown codec ", int{codec_byte}));
    const Codec codec = static_cast<Codec>(codec_byte);
    // every raw length is checked before anything is allocated for it: against what the
    // stored bytes can decode to, and against the total of a plausible checkpoint
    if (codec == Codec::kRaw && raw_length != length) {
      r.Fail(Format("raw section '", name, "' has ", length, " bytes but claims ", raw_length));
    }
    if (raw_length > MaxDecompressedSize(codec, length) || raw_length > kMaxRawBytes - raw_total) {
      r.Fail(Format("section '", name, "' claims ", raw_length, " bytes from ", length, " stored bytes of ",
                    CodecName(codec)));
    }
    raw_total += raw_length;
    const auto payload = r.ReadRaw(length);
    if (Crc32(payload.data(), payload.size()) != crc) r.Fail("section '" + name + "' fails its CRC-32");
    if (i == 0) {
      if (name != "header") r.Fail("the first section is '" + name + "', not 'header'");
      if (codec != Codec::kRaw) r.Fail("the header section is compressed");
      ByteReader hr(payload, what + " (header)");
      c.header = ReadHeader(hr, format);
    } else {
      if (name == "header" || c.Has(name)) r.Fail("duplicate section '" + name + "'");
      std::vector<uint8_t> bytes = codec == Codec::kRaw
                                       ? std::vector<uint8_t>(payload.begin(), payload.end())
                                       : Decompress(codec, payload, raw_length, what + ": section '" + name + "'");
      c.sections.emplace_back(std::move(name), std::move(bytes));
      c.storage.push_back({codec, length});
    }
  }
  r.ExpectEnd();
  return c;
}

Checkpoint ReadCheckpointFile(const std::string& path) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw InputError("cannot read checkpoint '" + path + "': " + ec.message());
  if (size > kMaxFileBytes) throw InputError(Format("checkpoint '", path, "': implausible size ", size, " bytes"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError("cannot read checkpoint '" + path + "': " + std::strerror(errno));
  std::vector<uint8_t> bytes(size);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<uint64_t>(in.gcount()) != size) throw InputError("cannot read checkpoint '" + path + "': short read");
  return DecodeCheckpoint(bytes, "checkpoint " + path);
}

namespace {
// ckpt-<steps>.bin -> steps, or -1
int64_t StepsOf(const std::string& filename) {
  if (filename.rfind("ckpt-", 0) != 0 || filename.size() < 10 || filename.substr(filename.size() - 4) != ".bin")
    return -1;
  const std::string digits = filename.substr(5, filename.size() - 9);
  if (digits.empty() || !std::all_of(digits.begin(), digits.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) {
    return -1;
  }
  return digits.size() > 18 ? -1 : std::stoll(digits);
}
}  // namespace

std::vector<std::string> ListCheckpoints(const std::string& dir) {
  std::vector<std::pair<int64_t, std::string>> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const int64_t steps = StepsOf(e.path().filename().string());
    if (steps >= 0 && e.is_regular_file(ec)) found.emplace_back(steps, e.path().string());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::string> paths;
  for (auto& f : found) paths.push_back(std::move(f.second));
  return paths;
}

std::string WriteCheckpointFile(const std::string& dir, const Checkpoint& checkpoint, int keep,
                                const CheckpointWriteOptions& options) {
  CheckFormat(options.format);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) ThrowIoError(dir, ec.value(), "create");
  const std::string name = "ckpt-" + std::to_string(checkpoint.header.global_steps) + ".bin";
  const std::string path = (fs::path(dir) / name).string();
  // the bytes of EncodeCheckpoint, written piece by piece: the payloads (a replay can be
  // gigabytes) go to the file from where they are held, or from their compressed form,
  // never copied into one buffer
  const std::vector<StoredSection> stored = StoreSections(checkpoint, options);
  const std::vector<uint8_t> preamble = EncodePreamble(checkpoint, options.format);
  std::vector<std::vector<uint8_t>> heads(stored.size());
  std::vector<std::span<const uint8_t>> parts;
  parts.reserve(1 + 2 * heads.size());
  parts.emplace_back(preamble);
  for (size_t i = 0; i < heads.size(); ++i) {
    const std::string& section = checkpoint.sections[i].first;
    ByteWriter w(section.size() + 48);
    AddSectionHead(w, section, stored[i], options.format);
    heads[i] = w.Take();
    parts.emplace_back(heads[i]);
    parts.emplace_back(stored[i].bytes);
  }
  // a checkpoint that could not be written leaves nothing under its name; one whose
  // `latest` could not be updated is removed again, so that `latest` keeps naming the
  // newest complete checkpoint (unless the new file replaced one of the same steps)
  const bool existed = fs::exists(path, ec);
  WriteFileAtomic(path, parts);
  try {
    WriteFileAtomic((fs::path(dir) / "latest").string(), name + "\n");
  } catch (const IoError&) {
    if (!existed) fs::remove(path, ec);
    throw;
  }
  const std::vector<std::string> all = ListCheckpoints(dir);
  for (size_t i = static_cast<size_t>(std::max(keep, 1)); i < all.size(); ++i) fs::remove(all[i], ec);
  return path;
}

Checkpoint LoadNewestCheckpoint(const std::string& dir, std::string* loaded_path, std::vector<std::string>* skipped) {
  std::vector<std::string> order;
  std::error_code ec;
  const fs::path latest = fs::path(dir) / "latest";
  if (fs::exists(latest, ec)) {
    std::ifstream in(latest);
    std::string name;
    std::getline(in, name);
    if (StepsOf(name) >= 0) order.push_back((fs::path(dir) / name).string());
  }
  for (const auto& p : ListCheckpoints(dir)) {
    if (std::find(order.begin(), order.end(), p) == order.end()) order.push_back(p);
  }
  if (order.empty()) throw InputError("no checkpoint in '" + dir + "'");
  std::string reasons;
  for (const auto& path : order) {
    try {
      Checkpoint c = ReadCheckpointFile(path);
      if (loaded_path != nullptr) *loaded_path = path;
      return c;
    } catch (const InputError& e) {
      if (skipped != nullptr) skipped->push_back(e.what());
      reasons += std::string(reasons.empty() ? "" : "; ") + e.what();
    }
  }
  throw InputError("no valid checkpoint in '" + dir + "': " + reasons);
}

}  // namespace asyncrl::io
