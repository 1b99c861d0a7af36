// ptukey/qtukey (analysis/studentized_range.hpp) against R 4.2.2 over a grid of q, k = 2..20 and
// df = 2..inf. The reference files and the R commands that made them are in tests/data/analysis:
//   ptukey_reference.R -> ptukey_reference.tsv: R's ptukey(q, k, df[, lower.tail = FALSE]) and the
//     same probabilities by R's integrate() of the defining double integral (ptukey_integrate.R).
//   qtukey_reference.R -> qtukey_reference.tsv: R's qtukey(p, k, df[, lower.tail = FALSE]).
// R's ptukey is itself inexact in places (about 3e-5 at df = 2, and its upper tail is 1 - lower),
// so every point is checked against R's integrate() to 1e-6 (itself good to ~2e-7 at worst, e.g.
// k = 10, q = 0.5, df = 100, where tighter tolerances here do not move our value), and against R's ptukey to 1e-6
// wherever R's ptukey agrees with R's integrate() to 5e-7; the points where it does not are
// counted and printed. Both only where R's value is above 1e-12.
#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <array>
#include <cmath>
#include <iostream>

#include "analysis/studentized_range.hpp"
#include "core/error.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

struct Row {
  double k, df, x, a, b, c = 0, d = 0;
};

// The rows of a reference table as (k, df, x, a, b, c, d), taken from the columns named in
// `columns` in that order (c and d stay 0 where the name is empty).
std::vector<Row> read_tsv(const std::string& name, const std::array<const char*, 7>& columns) {
  const auto t = natlab::test::RTable::read(name);
  std::array<std::size_t, 7> at{};
  for (std::size_t i = 0; i < 7; ++i) at[i] = *columns[i] ? t.column(columns[i]) : t.columns.size();
  auto get = [&](const std::vector<double>& r, std::size_t i) {
    return at[i] < r.size() ? r[at[i]] : 0.0;
  };
  std::vector<Row> rows;
  for (const auto& r : t.rows)
    rows.push_back({get(r, 0), get(r, 1), get(r, 2), get(r, 3), get(r, 4), get(r, 5), get(r, 6)});
  return rows;
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

class PtukeyGrid : public ::testing::TestWithParam<int> {};

TEST_P(PtukeyGrid, MatchesR) {
  const int k = GetParam();
  int checked = 0, r_inexact = 0;
  double worst_r = 0, worst_int = 0;
  for (const Row& row : read_tsv("ptukey_reference.tsv",
                                 {"k", "df", "q", "lower", "upper", "lower_int", "upper_int"})) {
    if (row.k != k) continue;
    for (bool upper : {false, true}) {
      const double r_value = upper ? row.b : row.a, integral = upper ? row.d : row.c;
      if (!(r_value > 1e-12) || !(integral > 1e-12)) continue;
      const double ours = ptukey(row.x, k, row.df, !upper);
      const std::string where = "q=" + std::to_string(row.x) + " k=" + std::to_string(k) +
                                " df=" + std::to_string(row.df) + (upper ? " upper" : " lower");
      EXPECT_LE(rel(ours, integral), 1e-6)
          << where << ": " << ours << " vs R integrate() " << integral;
      worst_int = std::max(worst_int, rel(ours, integral));
      if (rel(r_value, integral) <= 5e-7) {
        EXPECT_LE(rel(ours, r_value), 1e-6) << where << ": " << ours << " vs R ptukey " << r_value;
        worst_r = std::max(worst_r, rel(ours, r_value));
        ++checked;
      } else {
        ++r_inexact;
      }
    }
  }
  std::cout << "[ k = " << k << "  ] " << checked << " values within " << worst_r
            << " of R's ptukey, all within " << worst_int << " of R's integrate(); " << r_inexact
            << " where R's ptukey is off its own integrate() by > 5e-7\n";
  EXPECT_GT(checked, 40);
}

INSTANTIATE_TEST_SUITE_P(K, PtukeyGrid, ::testing::Values(2, 3, 4, 5, 6, 8, 10, 12, 15, 20));

TEST(Ptukey, TwoMeansIsStudentsT) {
  // For k = 2, Q = sqrt(2) |T| with T ~ t(df): ptukey(q, 2, df) = 2 pt(q / sqrt(2), df) - 1.
  for (double df : {1.0, 2.0, 3.5, 7.0, 40.0, 1e4})
    for (double q : {0.05, 0.7, 2.0, 6.0, 20.0}) {
      boost::math::students_t_distribution<double> t(df);
      const double upper = 2 * boost::math::cdf(boost::math::complement(t, q / std::sqrt(2.0)));
      EXPECT_LE(rel(ptukey(q, 2, df, false), upper), 1e-9) << q << " " << df;
      EXPECT_LE(rel(ptukey(q, 2, df), 1 - upper), 1e-9) << q << " " << df;
    }
}

TEST(Ptukey, TailsAddUpAndLimits) {
  for (int k : {2, 7, 20})
    for (double df : {2.0, 17.0, infinite_df})
      for (double q : {0.3, 2.5, 6.0})
        EXPECT_NEAR(ptukey(q, k, df) + ptukey(q, k, df, false), 1.0, 1e-12);
  EXPECT_EQ(ptukey(0, 3, 10), 0.0);
  EXPECT_EQ(ptukey(0, 3, 10, false), 1.0);
  EXPECT_EQ(ptukey(INFINITY, 3, 10), 1.0);
  // Large finite df approach infinite df (R switches to df = inf above 25000; we do not).
  EXPECT_NEAR(ptukey(3.3, 5, 1e7), ptukey(3.3, 5, infinite_df), 1e-7);
  // Far upper tail keeps its relative accuracy: 2 pt(-30/sqrt(2), 1000) for k = 2.
  boost::math::students_t_distribution<double> t(1000);
  EXPECT_LE(rel(ptukey(30, 2, 1000, false), 2 * boost::math::cdf(t, -30 / std::sqrt(2.0))), 1e-8);
}

TEST(Ptukey, FarLowerTailIsOne) {
  // ptukey(1e5, 3, 27) came out 1.4e-6. k = 2 is exact through Student's t; for k = 3
  // P(Q > q) <= 3 P(Q_2 > q) bounds the lower tail from below.
  for (double df : {3.0, 27.0, 1e4, infinite_df})
    for (double q : {50.0, 1e3, 3e4, 1e5, 1e9}) {
      double upper2 = 0;
      if (std::isinf(df)) {
        upper2 = std::erfc(q / 2);  // 2 * (1 - Phi(q / sqrt(2)))
      } else {
        boost::math::students_t_distribution<double> t(df);
        upper2 = 2 * boost::math::cdf(boost::math::complement(t, q / std::sqrt(2.0)));
      }
      EXPECT_NEAR(ptukey(q, 2, df), 1 - upper2, 1e-14) << q << " " << df;
      EXPECT_GE(ptukey(q, 3, df), 1 - 3 * upper2 - 1e-14) << q << " " << df;
      EXPECT_LE(ptukey(q, 3, df), 1.0);
    }
}

TEST(Ptukey, HugeDegreesOfFreedomAreInfinite) {
  // `stats ptukey 3.5 3 1e15` ended in an exception from Boost, 1e308 printed -nan.
  const double inf_value = ptukey(3.5, 3, infinite_df);
  for (double df : {1e10, 1e12, 1e15, 1e308}) {
    EXPECT_NEAR(ptukey(3.5, 3, df), inf_value, 1e-10) << df;
    EXPECT_LE(rel(ptukey(6, 10, df, false), ptukey(6, 10, infinite_df, false)), 1e-7) << df;
  }
}

TEST(Qtukey, FarUpperTailIsBracketedQuickly) {
  // Found by scripts/robustness-sweep.py: qtukey(1e-300, 3, 27, upper) ran for minutes.
  const double q = qtukey(1e-300, 3, 27, false);
  EXPECT_GT(q, 1e9);
  EXPECT_LE(rel(ptukey(q, 3, 27, false), 1e-300), 1e-6);
}

TEST(Ptukey, RejectsBadParameters) {
  EXPECT_THROW(ptukey(1, 1, 10), natlab::Error);
  EXPECT_THROW(ptukey(1, 3, 0.5), natlab::Error);
  EXPECT_THROW(qtukey(1.5, 3, 10), natlab::Error);
  EXPECT_THROW_MSG(StudentizedRange(1, 10), "studentized range: need at least 2 means, got 1");
}

class QtukeyGrid : public ::testing::TestWithParam<int> {};

TEST_P(QtukeyGrid, MatchesRAndInvertsPtukey) {
  // R's qtukey stops its secant iteration at a step of 1e-4 ("accurate to the 4th decimal
  // place", ?qtukey) and inherits its ptukey's error; for df >= 10 it is within 1e-7 of
  // uniroot(function(q) ptukey(q, k, df) - p, tol = 1e-14). So: 1e-6 against R for df >= 10,
  // 1e-4 for df = 5, none at df = 2, where R's ptukey is off by up to 2 % in the upper tail and
  // its qtukey(0.99, 20, 2) = 44.53 against 37.94 here (for k = 2 the exact value is
  // sqrt(2) qt(1 - (1 - p) / 2, df), checked below). Ours always inverts our ptukey to 1e-10.
  // R returns NaN (no convergence) at p = 0.05, k = 20; those rows check only the inversion.
  const int k = GetParam();
  double worst = 0;
  for (const Row& row :
       read_tsv("qtukey_reference.tsv", {"k", "df", "p", "q_lower", "q_upper", "", ""})) {
    if (row.k != k || row.x == 0.9 || row.x == 0.5) continue;
    const double q = qtukey(row.x, k, row.df);
    const double tol = row.df >= 10 ? 1e-6 : 1e-4;
    if (k == 2) {
      boost::math::students_t_distribution<double> t(row.df);
      const double exact =
          std::sqrt(2.0) * boost::math::quantile(boost::math::complement(t, (1 - row.x) / 2));
      EXPECT_LE(rel(q, exact), 1e-10) << "k=2 p=" << row.x << " df=" << row.df;
    }
    if (!std::isnan(row.a) && row.df > 2) {
      EXPECT_LE(rel(q, row.a), tol)
          << "p=" << row.x << " k=" << k << " df=" << row.df << ": " << q << " vs R " << row.a;
      if (row.df >= 10) worst = std::max(worst, rel(q, row.a));
    }
    EXPECT_NEAR(ptukey(q, k, row.df), row.x, 1e-10 * row.x);
    if (row.x == 0.05 && !std::isnan(row.b) &&
        row.df >= 10) {  // R's qtukey(0.05, lower.tail = FALSE) = qtukey(0.95)
      const double qu = qtukey(row.x, k, row.df, false);
      EXPECT_LE(rel(qu, row.b), tol) << "upper p=" << row.x << " k=" << k << " df=" << row.df;
      EXPECT_NEAR(ptukey(qu, k, row.df, false), row.x, 1e-10 * row.x);
    }
  }
  std::cout << "[ qtukey k = " << k << " ] within " << worst << " of R's qtukey for df >= 10\n";
}

INSTANTIATE_TEST_SUITE_P(K, QtukeyGrid, ::testing::Values(2, 3, 5, 10, 20));

TEST(Qtukey, Limits) {
  EXPECT_EQ(qtukey(0, 4, 20), 0.0);
  EXPECT_TRUE(std::isinf(qtukey(1, 4, 20)));
  EXPECT_EQ(qtukey(1, 4, 20, false), 0.0);
}

}  // namespace
