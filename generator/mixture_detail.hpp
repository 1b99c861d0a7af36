#pragma once
// Internal to generator/latent_prior*.cpp: the random numbers and small numerics they share.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "core/splitmix64.hpp"

namespace natlab::mixture_detail {

using Random = SplitMix64;

inline std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  return Random(a ^ (b * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL)).next();
}

inline constexpr double kLog2Pi = 1.8378770664093454836;

inline double log_sum_exp(const std::vector<double>& v) {
  const double m = *std::max_element(v.begin(), v.end());
  if (!std::isfinite(m)) return m;
  double s = 0;
  for (double x : v) s += std::exp(x - m);
  return m + std::log(s);
}

inline std::vector<double> data_variance(const std::vector<double>& x, int n, int d) {
  std::vector<double> mean(static_cast<std::size_t>(d), 0.0), var(static_cast<std::size_t>(d), 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j)
      mean[static_cast<std::size_t>(j)] += x[static_cast<std::size_t>(i) * d + j] / n;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < d; ++j) {
      const double e = x[static_cast<std::size_t>(i) * d + j] - mean[static_cast<std::size_t>(j)];
      var[static_cast<std::size_t>(j)] += e * e / n;
    }
  return var;
}

}  // namespace natlab::mixture_detail
