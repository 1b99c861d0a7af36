#pragma once
// The studentized range distribution (the distribution of Tukey's q), which Boost.Math lacks.
//
// q = (max - min) / s for k independent N(mu, sigma^2) means and an independent estimate s of sigma
// with df degrees of freedom (s^2 * df / sigma^2 ~ chi^2(df)); df = infinity means sigma is known.
// Equivalents of R's ptukey/qtukey (with nranges = 1), computed by adaptive Gauss-Kronrod
// quadrature from Boost.Math over Boost.Math's normal and chi-squared distributions; upper tails are
// integrated directly rather than taken as 1 - cdf, so small p-values keep their relative accuracy.
#include <limits>

namespace natlab::analysis {

class StudentizedRange {
 public:
  // k >= 2 means; df >= 1 (R requires df >= 2), or +infinity. Throws natlab::Error otherwise.
  StudentizedRange(int k, double df);
  int k() const { return k_; }
  double df() const { return df_; }

 private:
  int k_;
  double df_;
};

double cdf(const StudentizedRange& d, double q);             // P(Q <= q)
double cdf_upper(const StudentizedRange& d, double q);       // P(Q > q), accurate in the far tail
double quantile(const StudentizedRange& d, double p);        // q with P(Q <= q) = p
double quantile_upper(const StudentizedRange& d, double p);  // q with P(Q > q) = p

// R-style spellings: ptukey(q, nmeans, df, lower.tail), qtukey(p, nmeans, df, lower.tail).
double ptukey(double q, int k, double df, bool lower_tail = true);
double qtukey(double p, int k, double df, bool lower_tail = true);

inline constexpr double infinite_df = std::numeric_limits<double>::infinity();

}  // namespace natlab::analysis
