#include "analysis/correlation.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>
#include <string>

#include "analysis/nonparametric.hpp"
#include "core/error.hpp"

namespace natlab::analysis {

Correlation pearson(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw Error("correlation of samples of different sizes (" + std::to_string(x.size()) + " and " +
                std::to_string(y.size()) + ")");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Correlation c;
  c.n = x.size();
  c.df = static_cast<double>(c.n) - 2;
  c.r = c.t = c.p = nan;
  if (c.n < 2) return c;
  // A constant variable has no correlation (tested exactly: the sums below would leave rounding).
  if (std::all_of(x.begin(), x.end(), [&](double v) { return v == x[0]; }) ||
      std::all_of(y.begin(), y.end(), [&](double v) { return v == y[0]; }))
    return c;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < c.n; ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(c.n);
  my /= static_cast<double>(c.n);
  double sxy = 0, sxx = 0, syy = 0;
  for (std::size_t i = 0; i < c.n; ++i) {
    const double dx = x[i] - mx, dy = y[i] - my;
    sxy += dx * dy, sxx += dx * dx, syy += dy * dy;
  }
  if (!(sxx > 0) || !(syy > 0)) return c;
  c.r = std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
  if (c.n < 3) return c;
  if (std::abs(c.r) == 1) {
    c.t = std::copysign(std::numeric_limits<double>::infinity(), c.r);
    c.p = 0;
    return c;
  }
  c.t = c.r * std::sqrt(c.df / (1 - c.r * c.r));
  c.p = 2 * boost::math::cdf(boost::math::complement(
                boost::math::students_t_distribution<double>(c.df), std::abs(c.t)));
  return c;
}

Correlation spearman(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size())
    throw Error("correlation of samples of different sizes (" + std::to_string(x.size()) + " and " +
                std::to_string(y.size()) + ")");
  return pearson(mid_ranks(x), mid_ranks(y));
}

}  // namespace natlab::analysis
