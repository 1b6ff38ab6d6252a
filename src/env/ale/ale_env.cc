// The ALE adapter (include/asyncrl/env/ale.h), built when CMake finds the ALE.
#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>

#include "../common.h"
#include "ale/ale_interface.hpp"  // NOLINT: the ALE's headers, from its install
#include "ale/emucore/Deserializer.hxx"
#include "ale/emucore/MD5.hxx"
#include "ale/emucore/Serializer.hxx"
#include "asyncrl/env/ale.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "asyncrl/util/rng.h"

namespace asyncrl::env {
namespace {

namespace fs = std::filesystem;

constexpr std::uintmax_t kMinRomBytes = 2048;    // the smallest 2600 cartridge (2 KiB)
constexpr std::uintmax_t kMaxRomBytes = 524288;  // the largest bank-switched ones the ALE knows
constexpr int kScreenPixels = AleEnv::kScreenHeight * AleEnv::kScreenWidth;

// the ALE's process-wide pieces: its log level, and construction (see ale.h, Threads)
std::mutex& LoadMutex() {
  static std::mutex mutex;
  return mutex;
}

void SilenceAle() {
  static std::once_flag once;
  std::call_once(once, [] { ale::Logger::setMode(ale::Logger::Error); });
}

// The ROM behind each registered ALE id, and the options envs are built with.
struct AleTable {
  std::mutex mutex;                        // guards the rest
  std::map<std::string, std::string> rom;  // id -> ROM path
  AleOptions options;
};

AleTable& TheAleTable() {
  static AleTable table;
  return table;
}

// Registers `id` (once) with a factory that reads its ROM and the options at Make time.
void RegisterAleId(const std::string& id, const std::string& game, const std::string& rom_path) {
  AleTable& t = TheAleTable();
  bool fresh = false;
  {
    std::lock_guard lock(t.mutex);
    fresh = t.rom.find(id) == t.rom.end();
    t.rom[id] = rom_path;
  }
  if (!fresh) return;
  try {
    Register(AleEnv::SpecFor(game), [id] {
      std::string rom;
      AleOptions options;
      {
        AleTable& table = TheAleTable();
        std::lock_guard lock(table.mutex);
        rom = table.rom.at(id);
        options = table.options;
      }
      return std::make_unique<AleEnv>(rom, options);
    });
  } catch (...) {
    std::lock_guard lock(t.mutex);
    t.rom.erase(id);
    throw;
  }
}

// "SpaceInvaders" -> "space_invaders": the file name a ROM of that game has in ale-py and AutoROM
std::string SnakeCase(const std::string& camel) {
  std::string out;
  for (std::size_t i = 0; i < camel.size(); ++i) {
    const char c = camel[i];
    if (std::isupper(static_cast<unsigned char>(c))) {
      if (i > 0) out += '_';
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out;
}

void CheckObsType(const std::string& obs_type) {
  if (obs_type != "grayscale" && obs_type != "rgb") {
    throw InputError("env.ale_obs_type must be grayscale or rgb, got '" + obs_type + "'");
  }
}

}  // namespace

bool AleAvailable() { return true; }

std::string AleRomGame(const std::string& path) {
  const std::string what = "ROM " + path;
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw InputError(what + ": no such file");
  if (!fs::is_regular_file(status)) throw InputError(what + ": not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(what + ": cannot read its size (" + ec.message() + ")");
  if (size < kMinRomBytes || size > kMaxRomBytes) {
    throw InputError(Format(what, ": ", size, " bytes is not an Atari 2600 ROM image (2 KiB to 512 KiB)"));
  }
  std::ifstream in(path, std::ios::binary);
  const std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in.good() && !in.eof()) throw InputError(what + ": cannot be read");
  if (bytes.size() != size) throw InputError(what + ": changed while being read");
  const std::string md5 = ale::stella::MD5(bytes.data(), static_cast<uint32_t>(bytes.size()));
  // The ALE's own check: the MD5 must be one of its supported games. It would also accept a
  // file whose *name* is a game's with a warning, and loadROM exits the process on an image
  // it cannot emulate: only exact MD5 matches get that far.
  std::optional<std::string> game;
  try {
    SilenceAle();
    game = ale::ALEInterface::isSupportedROM(path);
  } catch (const std::exception& e) {
    throw InputError(what + ": " + e.what());
  }
  if (!game) {
    throw InputError(what + ": not an Atari 2600 ROM the ALE supports (MD5 " + md5 +
                     " is none of its games'; see README, Atari)");
  }
  return *game;
}

void RegisterAleRomsDir() {
  const char* dir = std::getenv("ALE_ROMS_DIR");
  if (dir == nullptr || *dir == '\0') return;
  std::error_code ec;
  std::vector<fs::path> roms;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().extension() == ".bin") roms.push_back(it->path());
  }
  std::sort(roms.begin(), roms.end());
  for (const fs::path& p : roms) {
    try {
      const std::string game = AleRomGame(p.string());
      RegisterAleId(AleGameId(game), game, fs::absolute(p).lexically_normal().string());
    } catch (const std::exception&) {
      // not a supported ROM, or its id taken: left out (asyncrl envs shows what is there)
    }
  }
}

void ConfigureAle(const AleOptions& options, const std::string& env_id) {
  CheckObsType(options.obs_type);
  // the built-ins first, $ALE_ROMS_DIR among them: rom_path then takes precedence over it
  RegisteredIds();
  if (!options.rom_path.empty()) {
    const std::string game = AleRomGame(options.rom_path);
    const std::string id = AleGameId(game);
    if (env_id.starts_with("ALE/") && env_id != id) {
      throw InputError("env.rom_path " + options.rom_path + " is the ROM of " + id + ", but env.id is " + env_id);
    }
    RegisterAleId(id, game, fs::absolute(options.rom_path).lexically_normal().string());
  }
  AleTable& t = TheAleTable();
  std::lock_guard lock(t.mutex);
  t.options = options;
  if (env_id.starts_with("ALE/") && t.rom.find(env_id) == t.rom.end()) {
    std::string name = env_id.substr(4);
    if (const std::size_t dash = name.rfind('-'); dash != std::string::npos) name.resize(dash);
    const char* dir = std::getenv("ALE_ROMS_DIR");
    std::string have;
    for (const auto& [id, rom] : t.rom) have += (have.empty() ? "" : ", ") + id;
    throw InputError("env.id " + env_id +
                     ": no ROM for it; set env.rom_path to the game's ROM file or ALE_ROMS_DIR to " +
                     "a folder holding " + SnakeCase(name) + ".bin (ALE_ROMS_DIR is " +
                     (dir ? std::string("'") + dir + "'" : std::string("unset")) +
                     "; ALE ids registered: " + (have.empty() ? "none" : have) + ")");
  }
}

std::optional<int> AleLivesOf(const Env& env) {
  const AleEnv* a = FindAleEnv(env);
  if (a == nullptr) return std::nullopt;
  return a->lives();
}

const AleEnv* FindAleEnv(const Env& env) {
  // through every wrapper (TimeLimit, GuardedEnv, the pixel stages, ...) down to the ALE env
  const Env* e = &env;
  for (int depth = 0; depth < 64 && e != nullptr; ++depth) {
    if (const auto* a = dynamic_cast<const AleEnv*>(e)) return a;
    const auto* w = dynamic_cast<const Wrapper*>(e);
    if (w == nullptr) return nullptr;
    e = &w->inner();
  }
  return nullptr;
}

EnvSpec AleEnv::SpecFor(const std::string& game) {
  return EnvSpec{.id = AleGameId(game),
                 .max_episode_steps = kMaxFrames,
                 .render_fps = 60.0,
                 .has_noop = true,
                 .noop_index = 0,  // both action sets start with NOOP
                 .render_height = kScreenHeight,
                 .render_width = kScreenWidth,
                 .seed_independent_start = true};
}

AleEnv::AleEnv(const std::string& rom_path, const AleOptions& options)
    : rgb_(options.obs_type == "rgb"), episodic_life_(options.episodic_life) {
  CheckObsType(options.obs_type);
  game_ = AleRomGame(rom_path);
  spec_ = SpecFor(game_);
  SilenceAle();
  {
    std::lock_guard lock(LoadMutex());
    ale_ = std::make_unique<ale::ALEInterface>();
    // one frame per Step and no randomness inside the ALE: frame skip, sticky actions and
    // the time limit are the pixel pipeline's and the TimeLimit's (ale.h)
    ale_->setInt("random_seed", 0);
    ale_->setFloat("repeat_action_probability", 0.0f);
    ale_->setInt("frame_skip", 1);
    ale_->setInt("max_num_frames_per_episode", 0);
    ale_->setBool("color_averaging", false);
    ale_->setBool("truncate_on_loss_of_life", false);
    ale_->loadROM(rom_path);
  }
  md5_ = ale_->theOSystem->console().properties().get(ale::stella::Cartridge_MD5);
  const ale::ActionVect actions = options.full_action_space ? ale_->getLegalActionSet() : ale_->getMinimalActionSet();
  for (const ale::Action a : actions) action_set_.push_back(static_cast<int>(a));
  action_space_ = Space::Discrete(static_cast<int>(action_set_.size()));
  const int channels = rgb_ ? 3 : 1;
  observation_space_ = Space::Box({channels, kScreenHeight, kScreenWidth},
                                  std::vector<float>(static_cast<std::size_t>(channels * kScreenPixels), 0.0f),
                                  std::vector<float>(static_cast<std::size_t>(channels * kScreenPixels), 1.0f));
  pixels_.resize(static_cast<std::size_t>(3 * kScreenPixels));
  lives_ = ale_->lives();
}

AleEnv::~AleEnv() = default;

int AleEnv::lives() const { return ale_->lives(); }
int AleEnv::episode_frame() const { return ale_->getEpisodeFrameNumber(); }

void AleEnv::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, static_cast<std::size_t>(observation_space_.Size()), *this);
  if (seed) {
    // the emulator's power-on randomness (RAM, RIOT timer) comes from this RNG
    ale_->theOSystem->console().system().rng().seed(static_cast<uint32_t>(detail::EnvSeed(*seed, spec_.id)));
  }
  // episodic life: after a lost life the game goes on (baselines' EpisodicLifeEnv)
  if (seed || !(episodic_life_ && life_lost_) || ale_->game_over(false)) ale_->reset_game();
  life_lost_ = false;
  needs_reset_ = false;
  lives_ = ale_->lives();
  WriteObs(obs);
}

StepResult AleEnv::Step(const Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  const int a = detail::CheckedDiscreteAction(action, action_space_.n, *this);
  detail::CheckObsBuffer(obs, static_cast<std::size_t>(observation_space_.Size()), *this);
  StepResult r;
  r.reward = static_cast<double>(ale_->act(static_cast<ale::Action>(action_set_[static_cast<std::size_t>(a)])));
  r.terminated = ale_->game_over(false);
  const int lives = ale_->lives();
  if (episodic_life_ && !r.terminated && lives < lives_ && lives > 0) {
    r.terminated = true;
    life_lost_ = true;
  }
  lives_ = lives;
  needs_reset_ = r.terminated;
  WriteObs(obs);
  return r;
}

void AleEnv::WriteObs(std::span<float> obs) const {
  uint8_t* screen = ale_->getScreen().getArray();
  constexpr float kScale = 1.0f / 255.0f;
  if (!rgb_) {
    ale_->theOSystem->colourPalette().applyPaletteGrayscale(pixels_.data(), screen, kScreenPixels);
    for (int i = 0; i < kScreenPixels; ++i)
      obs[static_cast<std::size_t>(i)] = pixels_[static_cast<std::size_t>(i)] * kScale;
    return;
  }
  ale_->theOSystem->colourPalette().applyPaletteRGB(pixels_.data(), screen, kScreenPixels);
  for (int c = 0; c < 3; ++c) {
    float* plane = obs.data() + static_cast<std::size_t>(c) * kScreenPixels;
    for (int i = 0; i < kScreenPixels; ++i) plane[i] = pixels_[static_cast<std::size_t>(3 * i + c)] * kScale;
  }
}

cv::Mat AleEnv::Render() const {
  cv::Mat image;
  RenderInto(image);
  return image;
}

void AleEnv::RenderInto(cv::Mat& out) const {
  out.create(kScreenHeight, kScreenWidth, CV_8UC3);
  ale_->theOSystem->colourPalette().applyPaletteRGB(out.data, ale_->getScreen().getArray(), kScreenPixels);
}

void AleEnv::RenderObservationInto(cv::Mat& out) const {
  if (rgb_) {
    RenderInto(out);
    return;
  }
  out.create(kScreenHeight, kScreenWidth, CV_8UC3);
  ale_->theOSystem->colourPalette().applyPaletteGrayscale(pixels_.data(), ale_->getScreen().getArray(), kScreenPixels);
  uint8_t* q = out.data;
  for (int i = 0; i < kScreenPixels; ++i, q += 3) q[0] = q[1] = q[2] = pixels_[static_cast<std::size_t>(i)];
}

std::vector<uint8_t> AleEnv::SaveState() const {
  StateWriter w(spec_.id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteString(md5_);
  p.WriteString(ale_->cloneState(/*include_rng=*/true).serialize());
  ale::stella::Serializer rng;
  ale_->theOSystem->console().system().rng().saveState(rng);
  p.WriteString(rng.get_str());
  p.WriteBlob(std::span<const uint8_t>(ale_->getScreen().getArray(), kScreenPixels));
  p.WriteBool(needs_reset_);
  p.WriteBool(life_lost_);
  p.WriteI32(lives_);
  return w.Finish();
}

void AleEnv::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, spec_.id, kStateVersion);
  const std::string md5 = r.ReadString();
  if (md5 != md5_) r.Fail("the state is of a ROM with MD5 " + md5 + ", this env runs " + md5_);
  const std::string ale_state = r.ReadString();
  const std::string rng = r.ReadString();
  const std::span<const uint8_t> screen = r.ReadBlob();
  if (screen.size() != static_cast<std::size_t>(kScreenPixels)) r.Fail(Format("screen of ", screen.size(), " bytes"));
  const bool needs_reset = r.ReadBool();
  const bool life_lost = r.ReadBool();
  const int lives = r.ReadI32();
  r.ExpectEnd();
  try {
    ale_->restoreState(ale::ALEState(ale_state));
    ale::stella::Deserializer in(rng);
    ale_->theOSystem->console().system().rng().loadState(in);
  } catch (const std::exception& e) {
    r.Fail(std::string("the ALE rejected its state: ") + e.what());
  }
  std::copy(screen.begin(), screen.end(), ale_->getScreen().getArray());
  needs_reset_ = needs_reset;
  life_lost_ = life_lost;
  lives_ = lives;
}

}  // namespace asyncrl::env
