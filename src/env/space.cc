#include <cmath>
#include <functional>
#include <numeric>

#include "asyncrl/env/env.h"
#include "asyncrl/util/error.h"

namespace asyncrl::env {

Space Space::Discrete(int n) {
  if (n <= 0) throw InputError(Format("Discrete(n) needs n >= 1, got ", n));
  Space s;
  s.kind = Kind::kDiscrete;
  s.n = n;
  return s;
}

Space Space::Box(std::vector<int> shape, std::vector<float> low, std::vector<float> high) {
  int64_t size = 1;
  for (int d : shape) {
    if (d <= 0) throw InputError(Format("Box shape dimensions must be >= 1, got ", d));
    size *= d;
  }
  if (static_cast<int64_t>(low.size()) != size || static_cast<int64_t>(high.size()) != size) {
    throw InputError(
        Format("Box of ", size, " elements needs as many bounds, got ", low.size(), " low and ", high.size(), " high"));
  }
  for (std::size_t i = 0; i < low.size(); ++i) {
    if (!(low[i] <= high[i])) {
      throw InputError(Format("Box bound ", i, ": low ", low[i], " is not <= high ", high[i]));
    }
  }
  Space s;
  s.kind = Kind::kBox;
  s.shape = std::move(shape);
  s.low = std::move(low);
  s.high = std::move(high);
  return s;
}

int Space::Size() const {
  if (kind == Kind::kDiscrete) return 1;
  return std::accumulate(shape.begin(), shape.end(), 1, std::multiplies<int>());
}

std::string Space::ToString() const {
  if (kind == Kind::kDiscrete) return Format("Discrete(", n, ")");
  std::string dims;
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) dims += 'x';
    dims += std::to_string(shape[i]);
  }
  return "Box(" + dims + ")";
}

bool Space::Contains(std::span<const float> x) const {
  if (kind == Kind::kDiscrete) {
    return x.size() == 1 && x[0] >= 0.0f && x[0] < static_cast<float>(n) && std::floor(x[0]) == x[0];
  }
  if (x.size() != low.size()) return false;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(x[i] >= low[i] && x[i] <= high[i])) return false;  // NaN is outside
  }
  return true;
}

}  // namespace asyncrl::env
