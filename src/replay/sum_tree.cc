#include "asyncrl/replay/sum_tree.h"

#include <algorithm>
#include <cmath>

#include "asyncrl/util/error.h"

namespace asyncrl::replay {

SumTree::SumTree(size_t capacity) : capacity_(capacity), leaves_(1) {
  ASYNCRL_CHECK(capacity >= 1, "SumTree capacity ", capacity);
  while (leaves_ < capacity) leaves_ *= 2;
  nodes_.assign(2 * leaves_, 0.0);
}

void SumTree::Set(size_t i, double p) {
  ASYNCRL_DCHECK(i < capacity_);
  ASYNCRL_DCHECK(std::isfinite(p) && p >= 0.0);
  size_t k = leaves_ + i;
  nodes_[k] = p;
  for (k /= 2; k >= 1; k /= 2) nodes_[k] = nodes_[2 * k] + nodes_[2 * k + 1];
}

size_t SumTree::Find(double u) const {
  ASYNCRL_DCHECK(Total() > 0.0 && u >= 0.0);
  size_t k = 1;
  while (k < leaves_) {
    const size_t left = 2 * k;
    if (u < nodes_[left] || nodes_[left + 1] <= 0.0) {
      // a u past this node's sum (rounding) with an empty right half stays on the left,
      // clamped to its sum: it ends on the left half's last positive leaf
      u = std::min(u, std::nextafter(nodes_[left], 0.0));
      k = left;
    } else {
      u -= nodes_[left];
      k = left + 1;
    }
  }
  return k - leaves_;
}

void SumTree::Clear() { std::fill(nodes_.begin(), nodes_.end(), 0.0); }

void SumTree::Assign(std::span<const double> priorities) {
  ASYNCRL_CHECK_EQ(priorities.size(), capacity_);
  std::fill(nodes_.begin(), nodes_.end(), 0.0);
  std::copy(priorities.begin(), priorities.end(), nodes_.begin() + static_cast<std::ptrdiff_t>(leaves_));
  for (size_t k = leaves_ - 1; k >= 1; --k) nodes_[k] = nodes_[2 * k] + nodes_[2 * k + 1];
}

}  // namespace asyncrl::replay
