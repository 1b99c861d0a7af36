// Every number of the ANOVA, Tukey, rank-test and repeated-measures tables against R 4.2.2.
// The expected values are read from tests/data/analysis/r_reference.txt, printed by
// make_datasets.R beside it (the R commands are in the script and repeated in each block); the
// data sets are that script's TSV files in the study-app layout.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "analysis/ratings.hpp"
#include "analysis/study.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

struct RReference {
  std::string file;
  std::vector<double> anova;                 // df_b, df_w, SS_b, SS_w, MS_b, MS_w, F, p
  std::vector<double> effect;                // eta^2, omega^2
  std::vector<natlab::test::RRecord> tukey;  // per pair: diff, lwr, upr, p adj, p by integrate()
  std::vector<double> kruskal, friedman;     // statistic, df, p
  std::vector<double> rm;                    // SS cond, SS error, df cond, df error, F, p
  std::vector<double> sphericity;            // GG eps, HF eps, p GG, p HF
};

// The block of r_reference.txt for `file`, as make_datasets.R computes it in R:
//   d <- read.delim(file, na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
//   summary(aov(rating ~ category, d)); TukeyHSD(aov(rating ~ category, d))
//   kruskal.test(rating ~ category, d); friedman.test(m) with m <- tapply(rating, list(participant, category), mean)
//   summary(aov(y ~ c + Error(s/c), long)); anova(lm(m ~ 1), X = ~1, test = "Spherical")
RReference r_reference(const std::string& file) {
  static const auto ref = natlab::test::RReference::read("r_reference.txt");
  const auto& b = ref.block(file);
  return {file,
          b.values("anova", 8),
          b.values("effect", 2),
          b.rows("tukey", 1, 5),
          b.values("kruskal", 3),
          b.values("friedman", 3),
          b.values("rm", 6),
          b.values("sphericity", 4)};
}

constexpr double tol = 1e-6;  // relative error allowed against R

void expect_rel(double actual, double expected, const std::string& what) {
  const double err = std::abs(actual - expected) / std::max(std::abs(expected), 1e-300);
  EXPECT_LE(err, tol) << what << ": got " << actual << ", R " << expected;
}

class AgainstR : public ::testing::TestWithParam<std::string> {};

TEST_P(AgainstR, EveryNumberMatches) {
  const RReference ref = r_reference(GetParam());
  const RatingTable table = read_ratings({natlab::test::fixture("analysis/" + ref.file)});
  const StudyResults r = analyze_study(table, StudyConfig{});
  const auto& a = r.anova;
  expect_rel(a.df_between, ref.anova[0], "df between");
  expect_rel(a.df_within, ref.anova[1], "df within");
  expect_rel(a.ss_between, ref.anova[2], "SS between");
  expect_rel(a.ss_within, ref.anova[3], "SS within");
  expect_rel(a.ms_between, ref.anova[4], "MS between");
  expect_rel(a.ms_within, ref.anova[5], "MS within");
  expect_rel(a.f, ref.anova[6], "F");
  expect_rel(a.p, ref.anova[7], "p");
  expect_rel(a.eta_squared, ref.effect[0], "eta^2");
  expect_rel(a.omega_squared, ref.effect[1], "omega^2");

  ASSERT_EQ(r.tukey.pairs.size(), ref.tukey.size());
  for (std::size_t i = 0; i < ref.tukey.size(); ++i) {
    const auto& p = r.tukey.pairs[i];
    const std::string& name = ref.tukey[i].labels[0];
    const std::vector<double>& v = ref.tukey[i].values;
    EXPECT_EQ(r.levels[p.a] + "-" + r.levels[p.b], name);
    expect_rel(p.diff, v[0], name + " diff");
    expect_rel(p.lwr, v[1], name + " lwr");
    expect_rel(p.upr, v[2], name + " upr");
    // R's ptukey (used by TukeyHSD) forms the upper tail as 1 - lower and is itself inexact at the
    // 1e-6 level in places (strong.tsv Orig-Gen: 4.9e-6 from R's own integrate()); there the
    // reference is the integral, and the test checks that the gap is R's, not ours.
    const double r_gap = std::abs(v[3] - v[4]) / v[4];
    EXPECT_LE(std::abs(p.p_adj - v[4]) / v[4], 1e-9) << name << " p adj against R's integrate()";
    if (r_gap <= tol / 2) {
      expect_rel(p.p_adj, v[3], name + " p adj");
    } else {
      std::cout << "[ note     ] " << ref.file << " " << name << ": R's TukeyHSD p adj " << v[3]
                << " is " << r_gap << " from R's integrate() " << v[4] << "; natlab gives "
                << p.p_adj << "\n";
      EXPECT_NEAR(std::abs(p.p_adj - v[3]) / v[3], r_gap, 1e-8);
    }
  }
  expect_rel(r.kruskal_wallis.statistic, ref.kruskal[0], "Kruskal-Wallis H");
  expect_rel(r.kruskal_wallis.df, ref.kruskal[1], "Kruskal-Wallis df");
  expect_rel(r.kruskal_wallis.p, ref.kruskal[2], "Kruskal-Wallis p");
  ASSERT_TRUE(r.friedman);
  expect_rel(r.friedman->statistic, ref.friedman[0], "Friedman statistic");
  expect_rel(r.friedman->df, ref.friedman[1], "Friedman df");
  expect_rel(r.friedman->p, ref.friedman[2], "Friedman p");
  ASSERT_TRUE(r.repeated);
  const auto& m = *r.repeated;
  expect_rel(m.ss_conditions, ref.rm[0], "RM SS conditions");
  expect_rel(m.ss_error, ref.rm[1], "RM SS error");
  expect_rel(m.df_conditions, ref.rm[2], "RM df conditions");
  expect_rel(m.df_error, ref.rm[3], "RM df error");
  expect_rel(m.f, ref.rm[4], "RM F");
  expect_rel(m.p, ref.rm[5], "RM p");
  expect_rel(m.gg_epsilon, ref.sphericity[0], "GG epsilon");
  expect_rel(m.hf_epsilon, ref.sphericity[1], "HF epsilon");
  expect_rel(m.p_gg, ref.sphericity[2], "GG p");
  expect_rel(m.p_hf, ref.sphericity[3], "HF p");
}

INSTANTIATE_TEST_SUITE_P(DataSets, AgainstR,
                         ::testing::Values("strong.tsv", "weak.tsv", "unbalanced.tsv"),
                         [](const auto& info) {
                           return info.param.substr(0, info.param.find('.'));
                         });

TEST(AgainstR, UnbalancedCountsMissingRatings) {
  // make_datasets.R set 6 ratings of unbalanced.tsv to n/a and dropped 17 rows:
  //   sum(read.delim("unbalanced.tsv")$rating == "n/a")  ->  6
  const RatingTable t = read_ratings({natlab::test::fixture("analysis/unbalanced.tsv")});
  EXPECT_EQ(t.missing, 6);
  EXPECT_EQ(t.rows.size(), 8u * 18u - 17u - 6u);
}

}  // namespace
