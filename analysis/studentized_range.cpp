#include "analysis/studentized_range.hpp"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/quadrature/gauss_kronrod.hpp>
#include <boost/math/tools/roots.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace natlab::analysis {
namespace {

using boost::math::quadrature::gauss_kronrod;

// Global adaptive Gauss-Kronrod (QUADPACK's QAG strategy) over Boost.Math's 21-point rule: keep
// bisecting the piece with the largest error estimate until the summed estimate is below
// rel_tol * |integral|. Unlike recursive bisection, pieces that contribute nothing stop early.
template <class F>
double integrate(F&& f, const double* breaks, std::size_t nbreaks, double rel_tol,
                 int max_pieces = 400) {
  struct Piece {
    double a, b, value, error;
  };
  std::vector<Piece> pieces;
  pieces.reserve(static_cast<std::size_t>(max_pieces) + nbreaks);
  // QUADPACK's scaling of the Kronrod-Gauss difference (qk21): |K - G| alone overstates the error
  // of the 21-point Kronrod value by orders of magnitude on smooth integrands.
  auto rule = [&](double a, double b) {
    double err = 0, l1 = 0;
    double v = gauss_kronrod<double, 21>::integrate(f, a, b, 0, 0.0, &err, &l1);
    if (l1 > 0 && err > 0) err = l1 * std::min(1.0, std::pow(200.0 * err / l1, 1.5));
    return Piece{a, b, v, err};
  };
  double total = 0, total_err = 0;
  for (std::size_t i = 0; i + 1 < nbreaks; ++i) {
    if (!(breaks[i + 1] > breaks[i])) continue;
    pieces.push_back(rule(breaks[i], breaks[i + 1]));
    total += pieces.back().value;
    total_err += pieces.back().error;
  }
  while (static_cast<int>(pieces.size()) < max_pieces && total_err > rel_tol * std::abs(total)) {
    auto worst = std::max_element(pieces.begin(), pieces.end(),
                                  [](const Piece& x, const Piece& y) { return x.error < y.error; });
    Piece p = *worst;
    double mid = 0.5 * (p.a + p.b);
    if (!(mid > p.a && mid < p.b)) break;  // cannot split further in double precision
    Piece left = rule(p.a, mid), right = rule(mid, p.b);
    *worst = left;
    pieces.push_back(right);
    total = 0;
    total_err = 0;
    for (const Piece& x : pieces) {
      total += x.value;
      total_err += x.error;
    }
  }
  return total;
}

constexpr double inner_tolerance = 1e-10;
constexpr double outer_tolerance = 1e-10;
constexpr double large_df = 5e10;

// Standard normal cdf and upper tail via erfc, so both are accurate deep in their tails.
inline double Phi(double z) { return 0.5 * std::erfc(-z * M_SQRT1_2); }
inline double Qn(double z) { return 0.5 * std::erfc(z * M_SQRT1_2); }
inline double phi(double z) { return 0.3989422804014326779 * std::exp(-0.5 * z * z); }

// P(z < X < z + w) for X ~ N(0, 1). Narrow intervals would lose digits as a difference of two
// close cdf values, so there phi(m) * Int_{-w/2}^{w/2} exp(-m t - t^2/2) dt (m the midpoint) is
// taken by 10-point Gauss-Legendre; otherwise the difference of the two smaller tails.
inline double normal_interval(double z, double w) {
  const double m = z + 0.5 * w;
  if (w < 1.0 && std::abs(m) * w < 4.0) {
    static const boost::math::quadrature::gauss<double, 10> gl;
    double h = 0.5 * w;
    double v = gl.integrate([&](double t) { return std::exp(-m * t - 0.5 * t * t); }, -h, h);
    return phi(m) * v;
  }
  if (z >= 0) return Qn(z) - Qn(z + w);
  if (z + w <= 0) return Phi(z + w) - Phi(z);
  return 1.0 - Phi(z) - Qn(z + w);
}

// Range of k standard normals, sigma known (df = infinity). With z the smallest of the k:
//   P(R <= w)  = k * Int phi(z) [Phi(z+w) - Phi(z)]^(k-1) dz
//   P(R > w)   = k * Int phi(z) { Q(z)^(k-1) - [Q(z) - Q(z+w)]^(k-1) } dz,
// the second written as Q^(k-1) * -expm1((k-1) log1p(-Q(z+w)/Q(z))) so that no 1 - p is formed.
// The mass sits around z = -w/2; beyond w/2 + 9 either side every integrand is below 1e-18 of it.
double range_known_sigma(double w, int k, bool upper) {
  if (!(w > 0)) return upper ? 1.0 : 0.0;
  if (std::isinf(w)) return upper ? 0.0 : 1.0;
  if (!upper && w > 10) {  // as in range_studentized: 1 minus the upper tail, found reliably
    const double u = range_known_sigma(w, k, true);
    if (u < 0.5) return 1.0 - u;
  }
  const double m = k - 1;
  const double centre = -0.5 * w;
  const double half = 0.5 * w + 9.0;
  const double spread = 3.0 / std::sqrt(static_cast<double>(k));  // width of the peak at small w
  const double breaks[] = {centre - half, centre - spread, centre, centre + spread, centre + half};
  double sum = 0;
  if (upper) {
    sum = integrate(
        [&](double z) {
          double a = Qn(z);
          if (a <= 0) return 0.0;
          double frac = std::min(Qn(z + w) / a, 1.0);
          double inner = frac >= 1.0 ? 1.0 : -std::expm1(m * std::log1p(-frac));
          return phi(z) * std::pow(a, m) * inner;
        },
        breaks, 5, inner_tolerance);
  } else {
    sum = integrate(
        [&](double z) {
          double b = normal_interval(z, w);
          return b > 0 ? phi(z) * std::pow(b, m) : 0.0;
        },
        breaks, 5, inner_tolerance);
  }
  return std::clamp(k * sum, 0.0, 1.0);
}

// Finite df: average the known-sigma probability over s = sqrt(chi^2_df / df), whose density is
// f(s) = 2 df s * dchisq(df s^2, df), over [0, s_hi] with pieces split at the 1e-22 tail points
// and around the mode.
double range_studentized(double q, int k, double df, bool upper) {
  // Beyond 5e10 degrees of freedom s = sqrt(chi^2_df / df) is 1 to within 1e-5 and the
  // difference from df = inf shrinks as 1/df (3.9e-6 at df = 1e5, 4e-11 at 1e10); Boost's
  // chi-squared quantile stops converging near 1e12.
  if (std::isinf(df) || df > large_df) return range_known_sigma(q, k, upper);
  if (!(q > 0)) return upper ? 1.0 : 0.0;
  if (std::isinf(q)) return upper ? 0.0 : 1.0;
  // Far out the lower tail is 1 minus a tiny upper tail; integrating it directly would have to
  // find a narrow peak in a piece thousands of units wide (ptukey(1e5, 3, 27) came out 1.4e-6).
  if (!upper && q > 10) {
    const double u = range_studentized(q, k, df, true);
    if (u < 0.5) return 1.0 - u;
  }
  const boost::math::chi_squared_distribution<double> chi2(df);
  const double tail = 1e-22;
  const double s_lo = std::sqrt(boost::math::quantile(chi2, tail) / df);
  const double s_hi = std::sqrt(boost::math::quantile(boost::math::complement(chi2, tail)) / df);
  const double s_mode = df > 1 ? std::sqrt((df - 1) / df) : 0.5 * (s_lo + s_hi);
  const double sd = 1.0 / std::sqrt(2.0 * df);
  // [0, s_lo] stays in: far in the upper tail (p below ~1e-20) the integrand's mass sits there.
  std::vector<double> breaks{
      0.0, s_lo, std::max(s_lo, s_mode - 2 * sd), s_mode, std::min(s_hi, s_mode + 2 * sd), s_hi};
  // The inner probability changes from 0 to 1 where q s is a few units: for large q with few df
  // that is a sliver near s = 0 (ptukey(3e4, 2, 3, upper) came out 1e-22 instead of 2.3e-13).
  for (double w : {0.5, 2.0, 8.0, 32.0})
    if (w / q > 0 && w / q < s_hi) breaks.push_back(w / q);
  std::sort(breaks.begin(), breaks.end());
  auto f = [&](double s) {
    if (s <= 0) return 0.0;
    double density = 2.0 * df * s * boost::math::pdf(chi2, df * s * s);
    return density == 0 ? 0.0 : density * range_known_sigma(q * s, k, upper);
  };
  return std::clamp(integrate(f, breaks.data(), breaks.size(), outer_tolerance), 0.0, 1.0);
}

void check_probability(double p) {
  if (!(p >= 0 && p <= 1))
    throw Error("studentized range: probability must be in [0, 1], got " + std::to_string(p));
}

// A starting value for the quantile: the approximation of Odeh & Evans (1974) for the normal
// quantile, corrected for k and df as in Copenhaver & Holland (1988) and R's qtukey.c (qinv).
double initial_quantile(double p, int k, double df) {
  const double ps = 0.5 - 0.5 * p;
  const double yi = std::sqrt(std::log(1.0 / (ps * ps)));
  double t =
      yi + ((((yi * -0.453642210148e-04 - 0.204231210125) * yi - 0.342242088547) * yi - 1.0) * yi +
            0.322232421088) /
               ((((yi * 0.38560700634e-02 + 0.103537752850) * yi + 0.531103462366) * yi +
                 0.588581570495) *
                    yi +
                0.993484626060e-01);
  const double vmax = 120.0;
  if (df < vmax) t += (t * t * t + t) / df / 4.0;
  double q = 0.8832 - 0.2368 * t;
  if (df < vmax) q += -1.214 / df + 1.208 * t / df;
  const double guess = t * (q * std::log(k - 1.0) + 1.4142);
  return std::isfinite(guess) && guess > 0 ? guess : 1.0;
}

// q with cdf (or upper tail) equal to p: bracket the root by steps of 25 % out from the initial
// value, then Boost.Math's TOMS 748 to about 1e-13 relative.
double solve(const StudentizedRange& d, double p, bool upper) {
  check_probability(p);
  const double at_zero = upper ? 1.0 : 0.0;  // the probability at q = 0
  if (p == at_zero) return 0.0;
  if (p == 1.0 - at_zero) return std::numeric_limits<double>::infinity();
  auto g = [&](double q) {
    return upper ? p - cdf_upper(d, q) : cdf(d, q) - p;
  };  // increasing in q
  const double p_lower = upper ? 1.0 - p : p;
  double a = initial_quantile(std::clamp(p_lower, 0.01, 0.999), d.k(), d.df());
  double ga = g(a);
  double b = a, gb = ga;
  // Steps of 25 %, growing by half each time: far tails (qtukey(1e-300, 3, 27, upper) is about
  // 1e11) are bracketed in a few dozen steps instead of hundreds of slow evaluations.
  double factor = 1.25;
  for (int i = 0; (ga > 0) == (gb > 0) && ga != 0 && gb != 0; ++i) {
    if (i > 200 || !std::isfinite(b) || b <= 0)
      throw Error("studentized range: cannot bracket the quantile");
    a = b;
    ga = gb;
    b = ga > 0 ? b / factor : b * factor;
    gb = g(b);
    factor = std::min(factor * 1.5, 1e6);
  }
  if (ga == 0) return a;
  if (gb == 0) return b;
  if (a > b) {
    std::swap(a, b);
    std::swap(ga, gb);
  }
  std::uintmax_t iterations = 100;
  auto r = boost::math::tools::toms748_solve(
      g, a, b, ga, gb, boost::math::tools::eps_tolerance<double>(43), iterations);
  return 0.5 * (r.first + r.second);
}

}  // namespace

StudentizedRange::StudentizedRange(int k, double df) : k_(k), df_(df) {
  if (k < 2) throw Error("studentized range: need at least 2 means, got " + std::to_string(k));
  if (!(df >= 1))
    throw Error("studentized range: degrees of freedom must be >= 1 or inf, got " +
                std::to_string(df));
}

double cdf(const StudentizedRange& d, double q) {
  return range_studentized(q, d.k(), d.df(), false);
}
double cdf_upper(const StudentizedRange& d, double q) {
  return range_studentized(q, d.k(), d.df(), true);
}
double quantile(const StudentizedRange& d, double p) { return solve(d, p, false); }
double quantile_upper(const StudentizedRange& d, double p) { return solve(d, p, true); }

double ptukey(double q, int k, double df, bool lower_tail) {
  StudentizedRange d(k, df);
  return lower_tail ? cdf(d, q) : cdf_upper(d, q);
}

double qtukey(double p, int k, double df, bool lower_tail) {
  StudentizedRange d(k, df);
  return lower_tail ? quantile(d, p) : quantile_upper(d, p);
}

}  // namespace natlab::analysis
