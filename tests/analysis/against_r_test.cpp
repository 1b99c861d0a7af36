// Every number of the ANOVA, Tukey, rank-test and repeated-measures tables against R 4.2.2.
// The expected values were printed by tests/data/analysis/make_datasets.R (the R commands are
// pasted beside each block); the data sets are that script's TSV files in the study-app layout.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "analysis/ratings.hpp"
#include "analysis/study.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

struct RReference {
  std::string file;
  std::array<double, 8> anova;
  std::array<double, 2> effect;
  std::vector<std::pair<std::string, std::array<double, 5>>> tukey;
  std::array<double, 3> kruskal, friedman;
  std::array<double, 6> rm;
  std::array<double, 4> sphericity;
};

RReference strong() {
  // tests/data/analysis/strong.tsv, read in R as in make_datasets.R:
  //   d <- read.delim("strong.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  // summary(aov(rating ~ category, d)): Df, Sum Sq, Mean Sq, F, p
  // eta2 = SSb/SSt, omega2 = (SSb - dfb*MSw)/(SSt + MSw)
  // TukeyHSD(aov): rows Gen-Bln Orig-Bln Orig-Gen ; diff, lwr, upr, p adj
  // last column: the same p by R's integrate(), pt_int(q, k, df, TRUE) of ptukey_integrate.R with
  //   q = |diff| / sqrt(MSw / 2 * (1/n_a + 1/n_b)); R's ptukey takes its upper tail as 1 - lower
  // kruskal.test(rating ~ category, d): statistic, df, p
  // m <- tapply(rating, list(participant, category), mean); friedman.test(m)
  // long <- data.frame(y = c(m), s = factor(row(m)), c = factor(col(m)))
  // summary(aov(y ~ c + Error(s/c), long)): SS cond, SS error, df cond, df error, F, p
  // sp <- anova(lm(m ~ 1), X = ~1, test = "Spherical"); by hand with C <- contr.poly(k), S <- t(C) %*% cov(m) %*% C:
  //   gg = sum(diag(S))^2 / (d * sum(S^2)), hf = ((n + 1) * d * gg - 2) / (d * (n - d * gg)), n = nrow(m) - 1
  //   anova.mlm prints: Greenhouse-Geisser epsilon: 0.7424 Huynh-Feldt epsilon:        0.8549
  RReference r;
  r.file = "strong.tsv";
  r.anova = {
      2.0000000000000000e+00, 8.7000000000000000e+01, 2.4466666666666665e+01,
      8.7933333333333337e+01, 1.2233333333333333e+01, 1.0107279693486590e+00,
      1.2103487490523122e+01, 2.3032670711261902e-05};  // df_b, df_w, SS_b, SS_w, MS_b, MS_w, F, p
  r.effect = {0.21767497034400946, 0.19791082492685858};  // eta^2, omega^2
  r.tukey = {
      // diff, lwr, upr, p adj (TukeyHSD), p by integrate()
      {"Gen-Bln",
       {-1.03333333333333321491, -1.65229695050952463120, -0.41436971615714179862,
        0.00041400308087446991, 0.00041400277025595050}},
      {"Orig-Bln",
       {0.13333333333333375, -0.48563028384285767, 0.75229695050952516, 0.86490488083259220,
        0.86490488080120265}},
      {"Orig-Gen",
       {1.1666666666666670e+00, 5.4770304949047555e-01, 1.7856302838428584e+00,
        6.3084770111188071e-05, 6.3084462632438063e-05}},
  };
  r.kruskal = {1.8139592120030763e+01, 2.0000000000000000e+00, 1.1509000770740413e-04};
  r.friedman = {12.8421052631578955783, 2.0000000000000000000, 0.0016269427617904013};
  r.rm = {8.1555555555555550e+00,
          5.3259259259259251e+00,
          2.0000000000000000e+00,
          1.8000000000000000e+01,
          1.3781641168289292e+01,
          2.3437836567059901e-04};  // SS cond, SS error, df cond, df error, F, p
  r.sphericity = {0.74243790768947970360, 0.85486000218621205349, 0.00110107600860263367,
                  0.00055908301435934698};  // GG eps, HF eps, p GG, p HF
  return r;
}

RReference weak() {
  // tests/data/analysis/weak.tsv, read in R as in make_datasets.R:
  //   d <- read.delim("weak.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  // summary(aov(rating ~ category, d)): Df, Sum Sq, Mean Sq, F, p
  // eta2 = SSb/SSt, omega2 = (SSb - dfb*MSw)/(SSt + MSw)
  // TukeyHSD(aov): rows Gen-Bln Orig-Bln Orig-Gen ; diff, lwr, upr, p adj
  // last column: the same p by R's integrate(), pt_int(q, k, df, TRUE) of ptukey_integrate.R with
  //   q = |diff| / sqrt(MSw / 2 * (1/n_a + 1/n_b)); R's ptukey takes its upper tail as 1 - lower
  // kruskal.test(rating ~ category, d): statistic, df, p
  // m <- tapply(rating, list(participant, category), mean); friedman.test(m)
  // long <- data.frame(y = c(m), s = factor(row(m)), c = factor(col(m)))
  // summary(aov(y ~ c + Error(s/c), long)): SS cond, SS error, df cond, df error, F, p
  // sp <- anova(lm(m ~ 1), X = ~1, test = "Spherical"); by hand with C <- contr.poly(k), S <- t(C) %*% cov(m) %*% C:
  //   gg = sum(diag(S))^2 / (d * sum(S^2)), hf = ((n + 1) * d * gg - 2) / (d * (n - d * gg)), n = nrow(m) - 1
  //   anova.mlm prints: Greenhouse-Geisser epsilon: 0.7914 Huynh-Feldt epsilon:        0.9322
  RReference r;
  r.file = "weak.tsv";
  r.anova = {
      2.000000000000000000,   447.000000000000000000, 5.924444444444369573,
      537.373333333333334849, 2.962222222222184786,   1.202177479492915646,
      2.464047341388947654,   0.086244972400860848};  // df_b, df_w, SS_b, SS_w, MS_b, MS_w, F, p
  r.effect = {0.0109045990739678952, 0.0064648113401503081};  // eta^2, omega^2
  r.tukey = {
      // diff, lwr, upr, p adj (TukeyHSD), p by integrate()
      {"Gen-Bln",
       {-0.23999999999999888, -0.53771938446900536, 0.05771938446900754, 0.14109986467478874,
        0.14109986468248936}},
      {"Orig-Bln",
       {0.0066666666666663765, -0.2910527178023400441, 0.3043860511356727971, 0.9984724868278260779,
        0.9984724868278245236}},
      {"Orig-Gen",
       {0.246666666666665257, -0.051052717802341163, 0.544386051135671734, 0.126528055792400007,
        0.126528055800660066}},
  };
  r.kruskal = {5.1312648663038880, 2.0000000000000000, 0.0768705505809755};
  r.friedman = {4.26315789473684248, 2.00000000000000000, 0.11864980407720682};
  r.rm = {
      0.394962962962962905, 1.335407407407407820, 2.000000000000000000, 18.000000000000000000,
      2.661859329931216767, 0.097111888243770442};  // SS cond, SS error, df cond, df error, F, p
  r.sphericity = {0.79141221057303623, 0.93217721924262509, 0.11259141619816215,
                  0.10191152546259979};  // GG eps, HF eps, p GG, p HF
  return r;
}

RReference unbalanced() {
  // tests/data/analysis/unbalanced.tsv, read in R as in make_datasets.R:
  //   d <- read.delim("unbalanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  // summary(aov(rating ~ category, d)): Df, Sum Sq, Mean Sq, F, p
  // eta2 = SSb/SSt, omega2 = (SSb - dfb*MSw)/(SSt + MSw)
  // TukeyHSD(aov): rows Gen-Bln Mix-Bln Orig-Bln Mix-Gen Orig-Gen Orig-Mix ; diff, lwr, upr, p adj
  // last column: the same p by R's integrate(), pt_int(q, k, df, TRUE) of ptukey_integrate.R with
  //   q = |diff| / sqrt(MSw / 2 * (1/n_a + 1/n_b)); R's ptukey takes its upper tail as 1 - lower
  // kruskal.test(rating ~ category, d): statistic, df, p
  // m <- tapply(rating, list(participant, category), mean); friedman.test(m)
  // long <- data.frame(y = c(m), s = factor(row(m)), c = factor(col(m)))
  // summary(aov(y ~ c + Error(s/c), long)): SS cond, SS error, df cond, df error, F, p
  // sp <- anova(lm(m ~ 1), X = ~1, test = "Spherical"); by hand with C <- contr.poly(k), S <- t(C) %*% cov(m) %*% C:
  //   gg = sum(diag(S))^2 / (d * sum(S^2)), hf = ((n + 1) * d * gg - 2) / (d * (n - d * gg)), n = nrow(m) - 1
  //   anova.mlm prints: Greenhouse-Geisser epsilon: 0.5837 Huynh-Feldt epsilon:        0.7626
  RReference r;
  r.file = "unbalanced.tsv";
  r.anova = {
      3.0000000000000000e+00, 1.1700000000000000e+02, 3.7784423821421711e+01,
      1.0714119601328906e+02, 1.2594807940473904e+01, 9.1573671806229962e-01,
      1.3753743507330949e+01, 9.6017959698097228e-08};  // df_b, df_w, SS_b, SS_w, MS_b, MS_w, F, p
  r.effect = {0.26071597185173506, 0.24024196219373825};  // eta^2, omega^2
  r.tukey = {
      // diff, lwr, upr, p adj (TukeyHSD), p by integrate()
      {"Gen-Bln",
       {0.22500000000000053, -0.44074635962391373, 0.89074635962391480, 0.81478050958632653,
        0.81478050958503112}},
      {"Mix-Bln",
       {0.767857142857143238, 0.067419199329277202, 1.468295086385009274, 0.025697747382682379,
        0.025697747382545530}},
      {"Orig-Bln",
       {1.3226744186046524e+00, 7.4038649818136226e-01, 1.9049623390279424e+00,
        1.9619961955097409e-07, 1.9619958942378449e-07}},
      {"Mix-Gen",
       {0.54285714285714270, -0.19541355267539573, 1.28112783838968114, 0.22678732940400725,
        0.22678732940304572}},
      {"Orig-Gen",
       {1.0976744186046519e+00, 4.7038698096586751e-01, 1.7249618562434361e+00,
        7.3954333347558965e-05, 7.3954333334279264e-05}},
      {"Orig-Mix",
       {0.55481727574750916, -0.10917416004099834, 1.21880871153601666, 0.13549861181283618,
        0.13549861180653477}},
  };
  r.kruskal = {3.1542250070313070e+01, 3.0000000000000000e+00, 6.5349223073145197e-07};
  r.friedman = {13.6153846153846149747, 3.0000000000000000000, 0.0034782965599045616};
  r.rm = {8.1440277777777812e+00,
          5.4318055555555524e+00,
          3.0000000000000000e+00,
          2.1000000000000000e+01,
          1.0495256846250234e+01,
          2.0049207316288846e-04};  // SS cond, SS error, df cond, df error, F, p
  r.sphericity = {0.58368434415498438028, 0.76259259453957939368, 0.00279208293889673118,
                  0.00089223157587179475};  // GG eps, HF eps, p GG, p HF
  return r;
}

constexpr double tol = 1e-6;  // relative error allowed against R

void expect_rel(double actual, double expected, const std::string& what) {
  const double err = std::abs(actual - expected) / std::max(std::abs(expected), 1e-300);
  EXPECT_LE(err, tol) << what << ": got " << actual << ", R " << expected;
}

class AgainstR : public ::testing::TestWithParam<RReference (*)()> {};

TEST_P(AgainstR, EveryNumberMatches) {
  const RReference ref = GetParam()();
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
    const auto& [name, v] = ref.tukey[i];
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

INSTANTIATE_TEST_SUITE_P(DataSets, AgainstR, ::testing::Values(&strong, &weak, &unbalanced),
                         [](const auto& info) {
                           return info.param().file.substr(0, info.param().file.find('.'));
                         });

TEST(AgainstR, UnbalancedCountsMissingRatings) {
  // make_datasets.R set 6 ratings of unbalanced.tsv to n/a and dropped 17 rows:
  //   sum(read.delim("unbalanced.tsv")$rating == "n/a")  ->  6
  const RatingTable t = read_ratings({natlab::test::fixture("analysis/unbalanced.tsv")});
  EXPECT_EQ(t.missing, 6);
  EXPECT_EQ(t.rows.size(), 8u * 18u - 17u - 6u);
}

}  // namespace
