#include "motion/smoothing.hpp"

#include <algorithm>
#include <cmath>

namespace natlab {

std::vector<Vec3> gaussian_smoothed(const std::vector<Vec3>& v, double sigma) {
  if (sigma <= 0 || v.size() < 2) return v;
  const int n = static_cast<int>(v.size()), r = static_cast<int>(std::ceil(3 * sigma));
  std::vector<double> kernel(static_cast<std::size_t>(2 * r + 1));
  for (int k = -r; k <= r; ++k)
    kernel[static_cast<std::size_t>(k + r)] = std::exp(-0.5 * k * k / (sigma * sigma));
  std::vector<Vec3> out(v.size());
  for (int f = 0; f < n; ++f) {
    Vec3 sum;
    double total = 0;
    for (int g = std::max(0, f - r); g <= std::min(n - 1, f + r); ++g) {
      const double w = kernel[static_cast<std::size_t>(g - f + r)];
      sum = sum + v[static_cast<std::size_t>(g)] * w;
      total += w;
    }
    out[static_cast<std::size_t>(f)] = sum * (1.0 / total);
  }
  return out;
}

}  // namespace natlab
