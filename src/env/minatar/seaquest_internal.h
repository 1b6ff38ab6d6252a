// Seaquest's state (spec section 5.2) and its byte layout, shared by the game and its tests
// (which script a state by encoding one and restoring it).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace asyncrl::env::minatar {

// A torpedo, an enemy bullet, a fish, an enemy sub or a diver. Fish, subs and divers use
// move_countdown (style E); only subs use fire_countdown (style E).
struct SeaquestObject {
  int x = 0;  // column
  int y = 0;  // row
  bool right = false;
  int move_countdown = 0;
  int fire_countdown = 0;
  bool operator==(const SeaquestObject&) const = default;
};

struct SeaquestState {
  int x = 5;  // the player's front cell
  int y = 0;
  bool facing_right = false;
  int oxygen = 200;
  int carried = 0;  // can go negative after a full load (spec 5.5)
  bool at_surface = true;
  bool terminal = false;
  // each in creation order (new at the end)
  std::vector<SeaquestObject> torpedoes, enemy_bullets, fish, subs, divers;
  int spawn_period = 20;
  int spawn_countdown = 20;
  int diver_countdown = 30;
  int move_period = 5;
  int fire_cooldown = 0;
  int ramp_level = 0;
};

// Every list is reserved to this many, so a step never allocates; a list that outgrows it
// would still be correct (a vector), only slower. The rules keep each far below it.
inline constexpr int kSeaquestListCapacity = 64;

SeaquestState SeaquestStart();

// Scalars in declaration order, then each list as u32 count and its objects; Decode throws
// InputError naming the game on bytes that are not such a state (wrong game, truncated,
// out-of-range positions or countdowns).
std::vector<uint8_t> EncodeSeaquest(const SeaquestState& s);
SeaquestState DecodeSeaquest(std::span<const uint8_t> bytes);

}  // namespace asyncrl::env::minatar
