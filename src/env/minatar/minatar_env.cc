// The MinAtar wrapper and registration (include/asyncrl/env/minatar/minatar_env.h).
#include "asyncrl/env/minatar/minatar_env.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "../common.h"
#include "asyncrl/env/minatar/freeway.h"
#include "asyncrl/env/registry.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env::minatar {
namespace {

constexpr std::string_view kPrefix = "MinAtar/";
constexpr int kMaxChannels = 10;
constexpr int kFreewaySteps = 2501;  // spec 1.8: the clock ends every episode after this step

// Seeds below 2^32 seed std::mt19937 as themselves (the original's RandomState(seed)).
uint32_t FoldSeed(uint64_t seed) { return static_cast<uint32_t>(seed ^ (seed >> 32)); }

// One colour per channel (RGB), the later channel drawn when a cell is in several.
constexpr uint8_t kPalette[kMaxChannels][3] = {
    {255, 220, 40}, {230, 50, 50},  {120, 120, 255}, {60, 200, 90},  {240, 140, 30},
    {200, 80, 220}, {80, 220, 220}, {250, 250, 250}, {170, 170, 60}, {255, 130, 170},
};

struct Parsed {
  const GameEntry* game;
  bool minimal;
};

std::optional<Parsed> ParseId(std::string_view id) {
  if (!id.starts_with(kPrefix)) return std::nullopt;
  id.remove_prefix(kPrefix.size());
  for (const GameEntry& g : Games()) {
    const std::string_view name = g.name;
    if (!id.starts_with(name)) continue;
    const std::string_view version = id.substr(name.size());
    if (version == "-v0") return Parsed{&g, false};
    if (version == "-v1") return Parsed{&g, true};
  }
  return std::nullopt;
}

EnvSpec SpecFor(const GameEntry& g, bool minimal) {
  return EnvSpec{.id = std::string(kPrefix) + g.name + (minimal ? "-v1" : "-v0"),
                 .max_episode_steps = g.max_episode_steps,
                 .render_fps = 10.0,
                 .has_noop = true,
                 .noop_index = 0,  // no-op is index 0 of the full set and of every minimal set
                 .render_height = kGrid * MinAtarEnv::kRenderCell,
                 .render_width = kGrid * MinAtarEnv::kRenderCell,
                 .deterministic_reset = true};
}

std::vector<int> ActionSet(const GameEntry& g, bool minimal) {
  if (minimal) return g.minimal_actions;
  return {kNoop, kLeft, kUp, kRight, kDown, kFire};
}

}  // namespace

// Adding a game: its source in CMakeLists.txt (the MinAtar block) and one row here.
const std::vector<GameEntry>& Games() {
  static const std::vector<GameEntry> kGames = {
      {"Asterix", &MakeAsterix, {kNoop, kLeft, kUp, kRight, kDown}},
      {"Breakout", &MakeBreakout, {kNoop, kLeft, kRight}},
      // the clock as asyncrl's time limit (freeway.h)
      {"Freeway", &MakeFreewayWithoutClock, {kNoop, kUp, kDown}, kFreewaySteps},
      {"Seaquest", &MakeSeaquest, {kNoop, kLeft, kUp, kRight, kDown, kFire}},
      {"SpaceInvaders", &MakeSpaceInvaders, {kNoop, kLeft, kRight, kFire}},
  };
  return kGames;
}

bool IsMinAtarId(std::string_view id) { return id.starts_with(kPrefix); }

std::unique_ptr<Env> MakeMinAtar(const std::string& id, const MinAtarOptions& options) {
  const std::optional<Parsed> parsed = ParseId(id);
  if (!parsed) {
    (void)SpecOf(id);  // InputError naming the nearest registered id
    throw InputError("'" + id + "' is not a MinAtar env id");
  }
  if (!(options.sticky_actions >= 0.0 && options.sticky_actions <= 1.0)) {
    throw InputError(Format("env.sticky_actions for ", id, " must be in [0, 1], got ", options.sticky_actions));
  }
  return std::make_unique<MinAtarEnv>(SpecFor(*parsed->game, parsed->minimal), parsed->game->make(),
                                      ActionSet(*parsed->game, parsed->minimal), options);
}

void RegisterMinAtarEnvs() {
  for (const GameEntry& g : Games()) {
    for (const bool minimal : {false, true}) {
      const EnvSpec spec = SpecFor(g, minimal);
      Register(spec, [id = spec.id] { return MakeMinAtar(id); });
    }
  }
}

MinAtarEnv::MinAtarEnv(EnvSpec spec, std::unique_ptr<Game> game, std::vector<int> action_set,
                       const MinAtarOptions& options)
    : spec_(std::move(spec)),
      game_(std::move(game)),
      action_set_(std::move(action_set)),
      options_(options),
      observation_space_(Space::Box({game_->channels(), kGrid, kGrid},
                                    std::vector<float>(static_cast<std::size_t>(game_->channels() * 100), 0.0f),
                                    std::vector<float>(static_cast<std::size_t>(game_->channels() * 100), 1.0f))),
      action_space_(Space::Discrete(static_cast<int>(action_set_.size()))),
      obs_size_(static_cast<std::size_t>(game_->channels() * 100)),
      stream_(FoldSeed(detail::EnvSeed(0, spec_.id))) {
  if (game_->channels() > kMaxChannels) throw InternalError(Format(game_->name(), ": more than 10 channels"));
  game_->set_ramping(options_.ramping);
  // the game starts in its start state (spec 1.3), reset from a stream of its own so that
  // building an env draws nothing from the env's stream
  Stream scratch;
  game_->Reset(scratch);
}

void MinAtarEnv::Observe(std::span<float> obs) const {
  std::memset(obs.data(), 0, obs_size_ * sizeof(float));
  game_->Observe(obs);
}

void MinAtarEnv::Reset(std::optional<uint64_t> seed, std::span<float> obs) {
  detail::CheckObsBuffer(obs, obs_size_, *this);
  if (seed) stream_.Seed(FoldSeed(*seed));
  game_->Reset(stream_);
  needs_reset_ = false;
  Observe(obs);
}

MinAtarEnv::ActResult MinAtarEnv::Act(int full_action) {
  // spec 1.4: the draw is made on every call, whatever p and whether or not the game ended
  if (stream_.Uniform() < options_.sticky_actions) full_action = last_action_;
  last_action_ = full_action;
  if (game_->terminal()) return {0, true};
  const int reward = game_->Act(full_action, stream_);
  return {reward, game_->terminal()};
}

StepResult MinAtarEnv::Step(const env::Action& action, std::span<float> obs) {
  if (needs_reset_) [[unlikely]]
    detail::ThrowStepAfterEnd(*this);
  const int a = detail::CheckedDiscreteAction(action, static_cast<int>(action_set_.size()), *this);
  detail::CheckObsBuffer(obs, obs_size_, *this);
  const ActResult r = Act(action_set_[static_cast<std::size_t>(a)]);
  needs_reset_ = r.terminal;
  Observe(obs);
  return {.reward = static_cast<double>(r.reward), .terminated = r.terminal};
}

cv::Mat MinAtarEnv::Render() const {
  cv::Mat image;
  RenderInto(image);
  return image;
}

void MinAtarEnv::RenderInto(cv::Mat& out) const {
  float chw[kMaxChannels * 100];
  Observe(std::span<float>(chw, obs_size_));
  out.create(kGrid * kRenderCell, kGrid * kRenderCell, CV_8UC3);
  const int channels = game_->channels();
  for (int r = 0; r < kGrid; ++r) {
    for (int c = 0; c < kGrid; ++c) {
      // background: a dark checkerboard, so empty cells are visible
      uint8_t rgb[3] = {24, 24, 32};
      if ((r + c) % 2 == 1) rgb[0] = rgb[1] = rgb[2] = 36;
      for (int k = 0; k < channels; ++k) {
        if (chw[k * 100 + r * kGrid + c] != 0.0f) std::memcpy(rgb, kPalette[k], 3);
      }
      for (int y = 0; y < kRenderCell; ++y) {
        uint8_t* row = out.ptr<uint8_t>(r * kRenderCell + y) + c * kRenderCell * 3;
        for (int x = 0; x < kRenderCell; ++x) std::memcpy(row + 3 * x, rgb, 3);
      }
    }
  }
}

std::vector<uint8_t> MinAtarEnv::SaveState() const {
  StateWriter w(spec_.id, kStateVersion);
  ByteWriter& p = w.payload();
  p.WriteU8(static_cast<uint8_t>(last_action_));
  p.WriteBool(needs_reset_);
  std::ostringstream mt;
  mt << stream_.engine();
  p.WriteString(mt.str());
  p.WriteBlob(game_->SaveState());
  return w.Finish();
}

void MinAtarEnv::RestoreState(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, spec_.id, kStateVersion);
  const int last = r.ReadU8();
  if (std::find(action_set_.begin(), action_set_.end(), last) == action_set_.end()) {
    r.Fail(Format("last executed action ", last, " is not in the action set"));
  }
  const bool needs_reset = r.ReadBool();
  std::istringstream text(r.ReadString());
  std::mt19937 engine;
  text >> engine;
  if (text.fail() || !(text >> std::ws).eof()) r.Fail("the random stream's state does not parse");
  const std::span<const uint8_t> game = r.ReadBlob();
  r.ExpectEnd();
  game_->RestoreState(game);  // throws before anything has changed, or changes only the game
  last_action_ = last;
  needs_reset_ = needs_reset;
  stream_.engine() = engine;
}

}  // namespace asyncrl::env::minatar
