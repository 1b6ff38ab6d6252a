// A sum tree over non-negative priorities: O(log n) update and O(log n) sampling of an
// index with probability priority / total (Schaul et al. 2016, "Prioritized Experience
// Replay", §3.3 and Appendix B.2.1: the proportional variant).
//
// Layout: a complete binary tree of L = the next power of two >= capacity leaves in one
// array, root at 1, node k's children at 2k and 2k + 1, leaf i at L + i. Sums are kept in
// double and every update recomputes the path to the root from the children (no running
// deltas), so an internal node is always exactly left + right: the tree is a pure
// function of its leaves, and rebuilding it from saved leaves gives the same bits.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace asyncrl::replay {

class SumTree {
 public:
  // capacity >= 1 leaves, all priorities 0.
  explicit SumTree(size_t capacity);

  size_t capacity() const { return capacity_; }
  // Sets leaf i (< capacity) to priority p (finite, >= 0).
  void Set(size_t i, double p);
  double Get(size_t i) const { return nodes_[leaves_ + i]; }
  double Total() const { return nodes_[1]; }
  // The leaf i with prefix(i) <= u < prefix(i) + p_i, where prefix(i) is the sum of the
  // leaves before i; requires Total() > 0 and 0 <= u. A u at or beyond Total() (rounding
  // of a caller's u = x * Total()) gives the last leaf with a positive priority, so the
  // result always has p_i > 0.
  size_t Find(double u) const;
  // All priorities 0.
  void Clear();
  // Sets every leaf from priorities (size capacity) and rebuilds the tree.
  void Assign(std::span<const double> priorities);

 private:
  size_t capacity_;
  size_t leaves_;              // L, a power of two
  std::vector<double> nodes_;  // 2L; [0] unused
};

}  // namespace asyncrl::replay
