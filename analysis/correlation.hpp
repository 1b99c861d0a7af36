#pragma once
// Correlation of two paired samples with the two-sided test of R's cor.test: Pearson's r with
// t = r sqrt((n - 2) / (1 - r²)) on n - 2 degrees of freedom, and Spearman's rho (Pearson's r
// of the mid-ranks) with the same t approximation, as cor.test(method = "spearman",
// exact = FALSE) computes it.
#include <cstddef>
#include <vector>

namespace natlab::analysis {

struct Correlation {
  std::size_t n = 0;
  double r = 0;   // Pearson r or Spearman rho; NaN when a variable is constant or n < 2
  double t = 0;   // ±Inf when |r| = 1
  double df = 0;  // n - 2
  double p = 0;   // two-sided; NaN when n < 3 or r is NaN
};

// Throws natlab::Error when x and y differ in length.
Correlation pearson(const std::vector<double>& x, const std::vector<double>& y);
Correlation spearman(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace natlab::analysis
