// MinAtar (Young & Tian 2019), reimplemented from ../shared/reference/minatar.md (a rules
// specification; the GPL-3.0 original is neither copied nor translated).
//
// The contract between the five games and the env that wraps them (minatar_env.cc): a Game is
// the pure rules of one game on the 10x10 grid; the wrapper owns the sticky-action rule
// (spec 1.4), the action set (v0 full, v1 minimal), the Env interface, the observation
// layout (channels first, C x 10 x 10 of 0/1 floats) and rendering.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

namespace asyncrl::env::minatar {

inline constexpr int kGrid = 10;

// Full-set action indices (spec 1.2).
enum Action : int { kNoop = 0, kLeft = 1, kUp = 2, kRight = 3, kDown = 4, kFire = 5 };
inline constexpr int kNumActions = 6;

// The one random stream the sticky rule and the game share (spec 1.5): std::mt19937, whose
// 32-bit outputs equal NumPy's legacy RandomState(seed), with the original's primitives, so a
// bit-exact comparison against the original's trajectories is possible.
class Stream {
 public:
  explicit Stream(uint32_t seed = 5489u) : mt_(seed) {}
  void Seed(uint32_t seed) { mt_.seed(seed); }
  // U: one double in [0, 1) from two outputs a, b: ((a >> 5) * 2^26 + (b >> 6)) / 2^53.
  double Uniform() {
    const uint32_t a = mt_() >> 5, b = mt_() >> 6;
    return (a * 67108864.0 + b) / 9007199254740992.0;
  }
  // Uniform integer in [lo, hi], both included, by masked rejection; lo == hi consumes nothing.
  int Integer(int lo, int hi) {
    const uint32_t n1 = static_cast<uint32_t>(hi - lo);  // n - 1
    if (n1 == 0) return lo;
    uint32_t mask = n1;
    mask |= mask >> 1, mask |= mask >> 2, mask |= mask >> 4, mask |= mask >> 8, mask |= mask >> 16;
    uint32_t v;
    do v = mt_() & mask;
    while (v > n1);
    return lo + static_cast<int>(v);
  }
  std::mt19937& engine() { return mt_; }
  const std::mt19937& engine() const { return mt_; }

 private:
  std::mt19937 mt_;
};

// The rules of one game. Not thread-safe; one per env.
class Game {
 public:
  virtual ~Game() = default;
  virtual const char* name() const = 0;  // "Breakout", "SpaceInvaders", ...
  virtual int channels() const = 0;      // C of spec 1.1
  // The channel names of spec 1.1, in order (keep the original's spelling "guage").
  virtual std::vector<std::string> channel_names() const = 0;
  // Start state; draws only what the game's section says it draws at reset.
  virtual void Reset(Stream& rng) = 0;
  // One step with a full-set action (already through the sticky rule). Returns the reward;
  // sets terminal(). After termination the wrapper does not call Act (it returns 0, true).
  virtual int Act(int action, Stream& rng) = 0;
  virtual bool terminal() const = 0;
  // Cell (row r, column c, channel k) of the current state (spec 1.1: computed from the state,
  // no side effects, no random draws). The wrapper writes obs[k*100 + r*10 + c].
  virtual void Observe(std::span<float> chw) const = 0;  // size channels()*100, zeroed by caller
  // Everything the state holds (not the stream: the wrapper saves that), little-endian bytes.
  virtual std::vector<uint8_t> SaveState() const = 0;
  // Throws InputError naming the game when the bytes are not a state of this game.
  virtual void RestoreState(std::span<const uint8_t> bytes) = 0;
  void set_ramping(bool on) { ramping_ = on; }
  bool ramping() const { return ramping_; }

 protected:
  bool ramping_ = true;
};

std::unique_ptr<Game> MakeAsterix();
std::unique_ptr<Game> MakeBreakout();
std::unique_ptr<Game> MakeFreeway();
std::unique_ptr<Game> MakeSeaquest();
std::unique_ptr<Game> MakeSpaceInvaders();

}  // namespace asyncrl::env::minatar
