// MinAtar Seaquest, from ../shared/reference/minatar.md section 5 (the spec's phases are
// cited as 5.3.N). The object lists keep creation order and are walked newest first; their
// capacity is reserved at construction, so a step does not allocate.
#include <string>
#include <vector>

#include "asyncrl/env/minatar/game.h"
#include "asyncrl/env/state_io.h"
#include "asyncrl/util/error.h"
#include "seaquest_internal.h"

namespace asyncrl::env::minatar {
namespace {

constexpr char kName[] = "Seaquest";
constexpr uint32_t kStateVersion = 1;
constexpr int kMaxOxygen = 200;
constexpr int kInitialSpawnPeriod = 20;
constexpr int kDiverSpawnPeriod = 30;
constexpr int kInitialMovePeriod = 5;
constexpr int kDiverMovePeriod = 5;
constexpr int kFireCooldown = 5;
constexpr int kSubFirePeriod = 10;
constexpr int kMaxCarried = 6;

bool OffGrid(int x) { return x < 0 || x > 9; }
int Step(bool right) { return right ? 1 : -1; }

// Removes element i, keeping the order of the rest (no allocation).
void RemoveAt(std::vector<SeaquestObject>& v, std::size_t i) { v.erase(v.begin() + static_cast<std::ptrdiff_t>(i)); }

// The oldest object of `v` in cell (x, y), or -1.
int FindOldest(const std::vector<SeaquestObject>& v, int x, int y) {
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (v[i].x == x && v[i].y == y) return static_cast<int>(i);
  }
  return -1;
}

// Copies `from` into `to` through assign, so `to` keeps its reserved capacity.
void AssignState(SeaquestState& to, const SeaquestState& from) {
  to.x = from.x, to.y = from.y, to.facing_right = from.facing_right;
  to.oxygen = from.oxygen, to.carried = from.carried, to.at_surface = from.at_surface;
  to.terminal = from.terminal;
  to.torpedoes.assign(from.torpedoes.begin(), from.torpedoes.end());
  to.enemy_bullets.assign(from.enemy_bullets.begin(), from.enemy_bullets.end());
  to.fish.assign(from.fish.begin(), from.fish.end());
  to.subs.assign(from.subs.begin(), from.subs.end());
  to.divers.assign(from.divers.begin(), from.divers.end());
  to.spawn_period = from.spawn_period, to.spawn_countdown = from.spawn_countdown;
  to.diver_countdown = from.diver_countdown, to.move_period = from.move_period;
  to.fire_cooldown = from.fire_cooldown, to.ramp_level = from.ramp_level;
}

class Seaquest final : public Game {
 public:
  Seaquest() {
    for (auto* list : {&s_.torpedoes, &s_.enemy_bullets, &s_.fish, &s_.subs, &s_.divers}) {
      list->reserve(kSeaquestListCapacity);
    }
  }
  const char* name() const override { return kName; }
  int channels() const override { return 10; }
  std::vector<std::string> channel_names() const override {
    return {"sub_front",  "sub_back",  "friendly_bullet", "trail",       "enemy_bullet",
            "enemy_fish", "enemy_sub", "oxygen_guage",    "diver_guage", "diver"};
  }
  void Reset(Stream&) override { AssignState(s_, SeaquestStart()); }
  bool terminal() const override { return s_.terminal; }
  int Act(int action, Stream& rng) override;
  void Observe(std::span<float> chw) const override;
  std::vector<uint8_t> SaveState() const override { return EncodeSeaquest(s_); }
  void RestoreState(std::span<const uint8_t> bytes) override { AssignState(s_, DecodeSeaquest(bytes)); }

 private:
  bool AtPlayer(const SeaquestObject& o) const { return o.x == s_.x && o.y == s_.y; }
  // Phases 7 and 9: move (style E) and the collision tests; true when the enemy is removed.
  bool MoveEnemy(SeaquestObject& e, int& reward);

  SeaquestState s_;
};

bool Seaquest::MoveEnemy(SeaquestObject& e, int& reward) {
  if (AtPlayer(e)) s_.terminal = true;
  if (e.move_countdown != 0) {
    --e.move_countdown;
    return false;
  }
  e.move_countdown = s_.move_period;
  e.x += Step(e.right);
  if (OffGrid(e.x)) return true;
  if (AtPlayer(e)) {
    s_.terminal = true;
    return false;
  }
  const int torpedo = FindOldest(s_.torpedoes, e.x, e.y);
  if (torpedo >= 0) {
    RemoveAt(s_.torpedoes, static_cast<std::size_t>(torpedo));
    ++reward;
    return true;
  }
  return false;
}

int Seaquest::Act(int action, Stream& rng) {
  SeaquestState& s = s_;
  if (s.terminal) return 0;  // 5.3.1
  int reward = 0;
  // 5.3.2: enemy spawn attempt (draws U, U, row even when dropped)
  if (s.spawn_countdown == 0) {
    SeaquestObject e;
    e.right = rng.Uniform() < 0.5;
    e.x = e.right ? 0 : 9;
    const bool sub = rng.Uniform() < 1.0 / 3.0;
    e.y = rng.Integer(1, 8);
    bool blocked = false;
    for (const auto* list : {&s.fish, &s.subs}) {
      for (const SeaquestObject& o : *list) blocked |= (o.y == e.y && o.right != e.right);
    }
    if (!blocked) {
      e.move_countdown = s.move_period;
      if (sub) {
        e.fire_countdown = kSubFirePeriod;
        s.subs.push_back(e);
      } else {
        s.fish.push_back(e);
      }
    }
    s.spawn_countdown = s.spawn_period;
  }
  // 5.3.3: diver spawn (never dropped)
  if (s.diver_countdown == 0) {
    SeaquestObject d;
    d.right = rng.Uniform() < 0.5;
    d.x = d.right ? 0 : 9;
    d.y = rng.Integer(1, 8);
    d.move_countdown = kDiverMovePeriod;
    s.divers.push_back(d);
    s.diver_countdown = kDiverSpawnPeriod;
  }
  // 5.3.4: the player
  if (action == kFire && s.fire_cooldown == 0) {
    s.torpedoes.push_back(SeaquestObject{s.x, s.y, s.facing_right, 0, 0});
    s.fire_cooldown = kFireCooldown;
  } else if (action == kLeft) {
    if (s.x > 0) --s.x;
    s.facing_right = false;
  } else if (action == kRight) {
    if (s.x < 9) ++s.x;
    s.facing_right = true;
  } else if (action == kUp) {
    if (s.y > 0) --s.y;
  } else if (action == kDown) {
    if (s.y < 8) ++s.y;
  }
  // 5.3.5: torpedoes, newest first; fish before subs, oldest first
  for (std::size_t i = s.torpedoes.size(); i-- > 0;) {
    SeaquestObject& t = s.torpedoes[i];
    t.x += Step(t.right);
    if (OffGrid(t.x)) {
      RemoveAt(s.torpedoes, i);
      continue;
    }
    int target = FindOldest(s.fish, t.x, t.y);
    std::vector<SeaquestObject>* list = &s.fish;
    if (target < 0) {
      target = FindOldest(s.subs, t.x, t.y);
      list = &s.subs;
    }
    if (target >= 0) {
      RemoveAt(*list, static_cast<std::size_t>(target));
      RemoveAt(s.torpedoes, i);
      ++reward;
    }
  }
  // 5.3.6: divers, newest first
  for (std::size_t i = s.divers.size(); i-- > 0;) {
    SeaquestObject& d = s.divers[i];
    if (AtPlayer(d) && s.carried < kMaxCarried) {
      RemoveAt(s.divers, i);
      ++s.carried;
    } else if (d.move_countdown == 0) {
      d.move_countdown = kDiverMovePeriod;
      d.x += Step(d.right);
      if (OffGrid(d.x)) {
        RemoveAt(s.divers, i);
      } else if (AtPlayer(d) && s.carried < kMaxCarried) {
        RemoveAt(s.divers, i);
        ++s.carried;
      }
    } else {
      --d.move_countdown;
    }
  }
  // 5.3.7: enemy subs, newest first; a sub removed here still fires this step
  for (std::size_t i = s.subs.size(); i-- > 0;) {
    SeaquestObject& sub = s.subs[i];
    const bool removed = MoveEnemy(sub, reward);
    if (sub.fire_countdown == 0) {
      sub.fire_countdown = kSubFirePeriod;
      s.enemy_bullets.push_back(SeaquestObject{sub.x, sub.y, sub.right, 0, 0});
    } else {
      --sub.fire_countdown;
    }
    if (removed) RemoveAt(s.subs, i);
  }
  // 5.3.8: enemy bullets, newest first (those just fired included)
  for (std::size_t i = s.enemy_bullets.size(); i-- > 0;) {
    SeaquestObject& b = s.enemy_bullets[i];
    if (AtPlayer(b)) s.terminal = true;
    b.x += Step(b.right);
    if (OffGrid(b.x)) {
      RemoveAt(s.enemy_bullets, i);
    } else if (AtPlayer(b)) {
      s.terminal = true;
    }
  }
  // 5.3.9: fish, newest first
  for (std::size_t i = s.fish.size(); i-- > 0;) {
    if (MoveEnemy(s.fish[i], reward)) RemoveAt(s.fish, i);
  }
  // 5.3.10
  if (s.spawn_countdown > 0) --s.spawn_countdown;
  if (s.diver_countdown > 0) --s.diver_countdown;
  if (s.fire_cooldown > 0) --s.fire_cooldown;
  // 5.3.11: oxygen and surfacing
  if (s.oxygen <= 0) s.terminal = true;
  if (s.y > 0) {
    --s.oxygen;
    s.at_surface = false;
  } else if (!s.at_surface) {
    if (s.carried == 0) {
      s.terminal = true;
    } else {
      s.at_surface = true;
      if (s.carried == kMaxCarried) {
        reward += s.oxygen * 10 / kMaxOxygen;
        s.carried = 0;
      }
      s.oxygen = kMaxOxygen;
      --s.carried;  // a full load leaves -1 (spec 5.5)
      // 5.4: the ramp
      if (ramping_ && (s.spawn_period > 1 || s.move_period > 2)) {
        if (s.move_period > 2 && s.ramp_level % 2 == 1) --s.move_period;
        if (s.spawn_period > 1) --s.spawn_period;
        ++s.ramp_level;
      }
    }
  }
  return reward;
}

void Seaquest::Observe(std::span<float> chw) const {
  const SeaquestState& s = s_;
  auto set = [&](int k, int r, int c) {
    const int i = k * 100 + r * 10 + c;
    chw[static_cast<std::size_t>(i)] = 1.0f;
  };
  set(0, s.y, s.x);
  set(1, s.y, s.facing_right ? s.x - 1 : s.x + 1);
  for (const SeaquestObject& t : s.torpedoes) set(2, t.y, t.x);
  auto moving = [&](const std::vector<SeaquestObject>& list, int k) {
    for (const SeaquestObject& o : list) {
      set(k, o.y, o.x);
      const int behind = o.x - Step(o.right);
      if (!OffGrid(behind)) set(3, o.y, behind);
    }
  };
  moving(s.fish, 5);
  moving(s.subs, 6);
  moving(s.divers, 9);
  for (const SeaquestObject& b : s.enemy_bullets) set(4, b.y, b.x);
  const int oxygen_cells = (s.oxygen > 0 ? s.oxygen : 0) * 10 / kMaxOxygen;
  for (int c = 0; c < oxygen_cells; ++c) set(7, 9, c);
  for (int c = 9 - s.carried; c <= 8; ++c) set(8, 9, c);  // empty when carried <= 0
}

void WriteList(ByteWriter& w, const std::vector<SeaquestObject>& v) {
  w.WriteU32(static_cast<uint32_t>(v.size()));
  for (const SeaquestObject& o : v) {
    w.WriteI32(o.x);
    w.WriteI32(o.y);
    w.WriteBool(o.right);
    w.WriteI32(o.move_countdown);
    w.WriteI32(o.fire_countdown);
  }
}

int ReadInt(ByteReader& r, const std::string& what, int lo, int hi) {
  const int32_t v = r.ReadI32();
  if (v < lo || v > hi) r.Fail(Format(what, " is ", v, ", outside ", lo, "..", hi));
  return v;
}

// Rows: torpedoes 0..8, enemies, divers and bullets 1..8; countdowns 0..max_move / 0..max_fire.
std::vector<SeaquestObject> ReadList(ByteReader& r, const char* what, int min_row, int max_move, int max_fire) {
  const uint32_t n = r.ReadU32();
  if (n > static_cast<uint32_t>(kSeaquestListCapacity)) {
    r.Fail(Format(what, " count ", n, " exceeds ", kSeaquestListCapacity));
  }
  std::vector<SeaquestObject> v(n);
  for (uint32_t i = 0; i < n; ++i) {
    const std::string item = Format(what, " ", i);
    v[i].x = ReadInt(r, item + " column", 0, 9);
    v[i].y = ReadInt(r, item + " row", min_row, 8);
    v[i].right = r.ReadBool();
    v[i].move_countdown = ReadInt(r, item + " move countdown", 0, max_move);
    v[i].fire_countdown = ReadInt(r, item + " fire countdown", 0, max_fire);
  }
  return v;
}

}  // namespace

SeaquestState SeaquestStart() { return SeaquestState{}; }

std::vector<uint8_t> EncodeSeaquest(const SeaquestState& s) {
  StateWriter sw(kName, kStateVersion);
  ByteWriter& w = sw.payload();
  w.WriteI32(s.x);
  w.WriteI32(s.y);
  w.WriteBool(s.facing_right);
  w.WriteI32(s.oxygen);
  w.WriteI32(s.carried);
  w.WriteBool(s.at_surface);
  w.WriteBool(s.terminal);
  WriteList(w, s.torpedoes);
  WriteList(w, s.enemy_bullets);
  WriteList(w, s.fish);
  WriteList(w, s.subs);
  WriteList(w, s.divers);
  w.WriteI32(s.spawn_period);
  w.WriteI32(s.spawn_countdown);
  w.WriteI32(s.diver_countdown);
  w.WriteI32(s.move_period);
  w.WriteI32(s.fire_cooldown);
  w.WriteI32(s.ramp_level);
  return sw.Finish();
}

SeaquestState DecodeSeaquest(std::span<const uint8_t> bytes) {
  ByteReader r = OpenState(bytes, kName, kStateVersion);
  SeaquestState s;
  s.x = ReadInt(r, "player column", 0, 9);
  s.y = ReadInt(r, "player row", 0, 8);
  s.facing_right = r.ReadBool();
  if ((s.facing_right && s.x == 0) || (!s.facing_right && s.x == 9)) {
    r.Fail(Format("the player cannot face ", s.facing_right ? "right in column 0" : "left in column 9"));
  }
  s.oxygen = ReadInt(r, "oxygen", -kMaxOxygen, kMaxOxygen);
  s.carried = ReadInt(r, "divers carried", -(1 << 30), kMaxCarried);
  s.at_surface = r.ReadBool();
  s.terminal = r.ReadBool();
  s.torpedoes = ReadList(r, "torpedo", 0, 0, 0);
  s.enemy_bullets = ReadList(r, "enemy bullet", 1, 0, 0);
  s.fish = ReadList(r, "fish", 1, kInitialMovePeriod, 0);
  s.subs = ReadList(r, "enemy sub", 1, kInitialMovePeriod, kSubFirePeriod);
  s.divers = ReadList(r, "diver", 1, kDiverMovePeriod, 0);
  s.spawn_period = ReadInt(r, "enemy spawn period", 1, kInitialSpawnPeriod);
  s.spawn_countdown = ReadInt(r, "enemy spawn countdown", 0, kInitialSpawnPeriod);
  s.diver_countdown = ReadInt(r, "diver spawn countdown", 0, kDiverSpawnPeriod);
  s.move_period = ReadInt(r, "enemy move period", 2, kInitialMovePeriod);
  s.fire_cooldown = ReadInt(r, "fire cooldown", 0, kFireCooldown);
  s.ramp_level = ReadInt(r, "ramp level", 0, kInitialSpawnPeriod - 1);
  r.ExpectEnd();
  return s;
}

std::unique_ptr<Game> MakeSeaquest() { return std::make_unique<Seaquest>(); }

}  // namespace asyncrl::env::minatar
