#pragma once
// The median of a list of numbers (the mean of the two middle values for an even count), in
// O(n) with nth_element. NaN for an empty list: callers that mean something else by "no
// values" say so themselves.
#include <algorithm>
#include <cmath>
#include <vector>

namespace natlab {

inline double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*std::max_element(v.begin(), mid) + *mid);
}

}  // namespace natlab
