#include "asyncrl/util/strings.h"

#include <algorithm>
#include <cctype>
#include <numeric>

namespace asyncrl {

std::size_t Levenshtein(std::string_view a, std::string_view b) {
  // one row of the dynamic-programming table: row[j] = distance(a[0..i), b[0..j))
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];  // distance(a[0..i-1), b[0..j-1))
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      const std::size_t substitute = diagonal + (a[i - 1] == b[j - 1] ? 0 : 1);
      row[j] = std::min({above + 1, row[j - 1] + 1, substitute});
      diagonal = above;
    }
  }
  return row[b.size()];
}

namespace {
std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}
}  // namespace

std::string NearestMatch(const std::string& query, const std::vector<std::string>& candidates) {
  const std::string q = Lower(query);
  const std::size_t limit = std::max<std::size_t>(2, q.size() / 2);
  const std::string* best = nullptr;
  std::size_t best_distance = limit + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = Levenshtein(q, Lower(c));
    if (d < best_distance) {
      best_distance = d;
      best = &c;
    }
  }
  return best != nullptr ? *best : std::string();
}

}  // namespace asyncrl
