// MinAtar Freeway, from ../shared/reference/minatar.md section 4: a chicken in column 4 crosses
// eight lanes of wrapping traffic; +1 a crossing, a hit only sends it back to the bottom.
#include "asyncrl/env/minatar/freeway.h"

#include <algorithm>
#include <memory>

#include "asyncrl/util/byte_io.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env::minatar {
namespace {

constexpr int kChickenCol = 4;
constexpr int kCooldown = 3;
constexpr int kClock = 2500;
constexpr int kCars = 8;

class Freeway final : public Game {
 public:
  explicit Freeway(bool clock) : clock_(clock) {}
  const char* name() const override { return "Freeway"; }
  int channels() const override { return 7; }
  std::vector<std::string> channel_names() const override {
    return {"chicken", "car", "speed1", "speed2", "speed3", "speed4", "speed5"};
  }

  void Reset(Stream& rng) override {
    s_ = FreewayState{};
    Randomize(rng);
    for (FreewayCar& car : s_.cars) car.col = 0;
  }

  int Act(int action, Stream& rng) override {
    if (s_.terminal) return 0;
    int reward = 0;
    // 4.3 step 2: down in row 9 still spends the cooldown
    if (s_.cooldown == 0 && (action == kUp || action == kDown)) {
      s_.cooldown = kCooldown;
      s_.row = action == kUp ? std::max(0, s_.row - 1) : std::min(kGrid - 1, s_.row + 1);
    }
    // step 3: a crossing
    if (s_.row == 0) {
      reward = 1;
      Randomize(rng);
      s_.row = kGrid - 1;
    }
    // step 4: tested before and after each car's move, so nothing passes through
    for (int k = 0; k < kCars; ++k) {
      FreewayCar& car = s_.cars[k];
      if (k + 1 == s_.row && car.col == kChickenCol) s_.row = kGrid - 1;
      if (car.timer == 0) {
        car.timer = car.speed;
        car.col = (car.col + (car.right ? 1 : kGrid - 1)) % kGrid;
        if (k + 1 == s_.row && car.col == kChickenCol) s_.row = kGrid - 1;
      } else {
        --car.timer;
      }
    }
    // steps 5-6
    if (s_.cooldown > 0) --s_.cooldown;
    if (clock_) {
      --s_.clock;
      if (s_.clock < 0) s_.terminal = true;
    }
    return reward;
  }

  bool terminal() const override { return s_.terminal; }

  void Observe(std::span<float> chw) const override {
    chw[0 * 100 + s_.row * kGrid + kChickenCol] = 1.0f;
    for (int k = 0; k < kCars; ++k) {
      const FreewayCar& car = s_.cars[k];
      const int row = (k + 1) * kGrid;
      chw[1 * 100 + row + car.col] = 1.0f;
      // the trail wraps round, in the channel of the car's speed
      const int behind = (car.col + (car.right ? kGrid - 1 : 1)) % kGrid;
      chw[(1 + car.speed) * 100 + row + behind] = 1.0f;
    }
  }

  std::vector<uint8_t> SaveState() const override { return EncodeFreeway(s_); }
  void RestoreState(std::span<const uint8_t> bytes) override { s_ = DecodeFreeway(bytes); }

 private:
  // 4.2: 8 speeds in [1, 5], then 8 U for the directions; countdowns set to the new speeds
  void Randomize(Stream& rng) {
    for (FreewayCar& car : s_.cars) car.speed = rng.Integer(1, 5);
    for (FreewayCar& car : s_.cars) car.right = rng.Uniform() > 0.5;
    for (FreewayCar& car : s_.cars) car.timer = car.speed;
  }

  bool clock_;
  FreewayState s_;
};

}  // namespace

std::vector<uint8_t> EncodeFreeway(const FreewayState& s) {
  ByteWriter w;
  w.WriteI32(s.row);
  w.WriteI32(s.cooldown);
  w.WriteI32(s.clock);
  for (const FreewayCar& car : s.cars) {
    w.WriteI32(car.col);
    w.WriteI32(car.speed);
    w.WriteBool(car.right);
    w.WriteI32(car.timer);
  }
  w.WriteBool(s.terminal);
  return w.Take();
}

FreewayState DecodeFreeway(std::span<const uint8_t> bytes) {
  ByteReader r(bytes, "MinAtar Freeway state");
  const auto in = [&](const char* what, int lo, int hi) {
    const int v = r.ReadI32();
    if (v < lo || v > hi) r.Fail(Format(what, " ", v, " outside [", lo, ", ", hi, "]"));
    return v;
  };
  FreewayState s;
  s.row = in("chicken row", 1, kGrid - 1);  // row 0 never holds the chicken between steps
  s.cooldown = in("chicken cooldown", 0, kCooldown);
  s.clock = in("clock", -1, kClock);
  for (FreewayCar& car : s.cars) {
    car.col = in("car column", 0, kGrid - 1);
    car.speed = in("car speed", 1, 5);
    car.right = r.ReadBool();
    car.timer = in("car countdown", 0, car.speed);
  }
  s.terminal = r.ReadBool();
  r.ExpectEnd();
  return s;
}

std::unique_ptr<Game> MakeFreeway() { return std::make_unique<Freeway>(/*clock=*/true); }
std::unique_ptr<Game> MakeFreewayWithoutClock() { return std::make_unique<Freeway>(/*clock=*/false); }

}  // namespace asyncrl::env::minatar
