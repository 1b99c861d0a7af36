// The ordinal mixed model (analysis/ordinal_model.hpp) against R 4.2.2's ordinal::clmm
// (r-cran-ordinal 2022.11.16). The data sets clmm-*.tsv were written by
// tests/data/analysis/make_clmm_datasets.R, and the expected values are read from its output,
// clmm_reference.txt; in R, per data set:
//   library(ordinal)
//   d <- read.delim("clmm-balanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]
//   d$category <- factor(d$category)
//   m  <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d, link = "logit")
//   m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = d, link = "logit")
//   summary(m)$coefficients[, c("Estimate", "Std. Error")]; unlist(m$ST); logLik(m); logLik(m0)
//   anova(m0, m)    # LR.stat, df, Pr(>Chisq)
//   confint(m)      # Wald, for the category effects
// R is not exact itself: its inner Newton stops at max |gradient| < 1e-4 and nlminb at its
// relative tolerance, so its estimates sit up to ~2e-5 from the optimum (natlab's log-likelihood
// is higher than R's on every data set, see LogLikelihoodIsAtLeastRs), and its standard errors
// come from a finite-difference Hessian (step 1e-4) of that slightly rough objective. R refitted
// with a tight control (gradTol = 1e-10, rel.tol = 1e-15: "tight" below) moves its estimates by
// up to 2.4e-5, but its standard errors by up to 6e-3 (balanced set): with gradTol = 1e-10 its
// inner Newton often stops at "step factor reduced below minimum", so that Hessian is the rougher
// one. natlab's Hessian is a central difference of the analytic gradient; its standard errors
// agree with R's default fit within 1e-5 on all three sets.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "analysis/ordinal_model.hpp"
#include "analysis/ratings.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

// A block of clmm_reference.txt; its title is the data set's file and size.
const natlab::test::RBlock& clmm_reference(const std::string& title) {
  static const auto ref = natlab::test::RReference::read("clmm_reference.txt");
  return ref.block(title);
}

struct ClmmReference {
  std::string file;
  std::vector<double> coef, se;  // 1|2, 2|3, 3|4, 4|5, categoryGen, categoryOrig
  std::vector<double> sd;        // stimulus, participant
  std::vector<double> loglik;    // m, m0
  std::vector<double> lrt;       // LR.stat, df, Pr(>Chisq)
  std::vector<double> null_coef, null_sd;
  std::vector<double> tight_coef, tight_se, tight_sd;
  double tight_loglik;
  std::vector<double> wald;  // Gen lower, upper, Orig lower, upper
};

ClmmReference read_reference(const std::string& file, const std::string& size) {
  const auto& b = clmm_reference(file + ": " + size);
  return {file,
          b.values("coef", 6),
          b.values("se", 6),
          b.values("sd", 2),
          b.values("loglik", 2),
          b.values("lrt", 3),
          b.values("null_coef", 4),
          b.values("null_sd", 2),
          b.values("tight_coef", 6),
          b.values("tight_se", 6),
          b.values("tight_sd", 2),
          b.value("tight_loglik"),
          b.values("wald", 4)};
}

std::vector<ClmmReference> references() {
  return {
      // 10 participants x 45 stimuli (15 per category) x 3 repetitions.
      read_reference("clmm-balanced.tsv", "1350 ratings, 10 participants, 45 stimuli"),
      // 40 n/a and 60 rows dropped, 12/15/9 stimuli, 2 repetitions.
      read_reference("clmm-unbalanced.tsv", "766 ratings, 12 participants, 36 stimuli"),
      // No participant effect in the data, so its SD is at the boundary (R: 1.0e-05, clmm leaves
      // it out of the Hessian below 1e-3).
      read_reference("clmm-nearzero.tsv", "1350 ratings, 10 participants, 45 stimuli"),
  };
}

const std::vector<std::string> kLevels = {"Bln", "Gen", "Orig"};

OrdinalAnalysis fit(const std::string& file) {
  return analyze_ordinal(read_ratings({natlab::test::fixture("analysis/" + file)}), kLevels);
}

// The coded data of a file, as analyze_ordinal builds it (sorted ids, ratings 1..5 -> 0..4).
OrdinalData coded(const std::string& file) {
  const RatingTable t = read_ratings({natlab::test::fixture("analysis/" + file)});
  std::map<std::string, int> p, s, l{{"Bln", 0}, {"Gen", 1}, {"Orig", 2}};
  for (const auto& r : t.rows) p.emplace(r.participant, 0), s.emplace(r.stimulus, 0);
  int i = 0;
  for (auto& [k, v] : p) v = i++;
  i = 0;
  for (auto& [k, v] : s) v = i++;
  OrdinalData d;
  for (const auto& r : t.rows) {
    d.y.push_back(static_cast<int>(r.value) - 1);
    d.level.push_back(l.at(r.group));
    d.participant.push_back(p[r.participant]);
    d.stimulus.push_back(s[r.stimulus]);
  }
  d.n_categories = 5;
  d.n_levels = 3;
  d.n_participants = static_cast<int>(p.size());
  d.n_stimuli = static_cast<int>(s.size());
  return d;
}

double max_abs_diff(const std::vector<double>& a, const double* b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST(OrdinalModel, MatchesRClmm) {
  for (const auto& ref : references()) {
    SCOPED_TRACE(ref.file);
    const OrdinalAnalysis a = fit(ref.file);
    const ClmmFit& m = a.fit;
    std::vector<double> coef = m.thresholds, se = m.threshold_se;
    coef.insert(coef.end(), m.effects.begin(), m.effects.end());
    se.insert(se.end(), m.effect_se.begin(), m.effect_se.end());
    ASSERT_EQ(coef.size(), 6u);
    const std::vector<double> sd{m.sd_stimulus, m.sd_participant},
        null_sd{a.null_fit.sd_stimulus, a.null_fit.sd_participant};
    const std::vector<double> wald{a.contrasts[0].lower, a.contrasts[0].upper, a.contrasts[1].lower,
                                   a.contrasts[1].upper};
    ASSERT_EQ(a.contrasts[0].a, 1u);  // Gen - Bln
    ASSERT_EQ(a.contrasts[1].a, 2u);  // Orig - Bln
    const double d_coef = max_abs_diff(coef, ref.coef.data()),
                 d_se = max_abs_diff(se, ref.se.data());
    const double d_sd = max_abs_diff(sd, ref.sd.data()),
                 d_null = max_abs_diff(a.null_fit.thresholds, ref.null_coef.data());
    const double d_null_sd = max_abs_diff(null_sd, ref.null_sd.data()),
                 d_wald = max_abs_diff(wald, ref.wald.data());
    const double d_ll = std::max(std::abs(m.log_likelihood - ref.loglik[0]),
                                 std::abs(a.null_fit.log_likelihood - ref.loglik[1]));
    const double d_lr = std::abs(a.lr - ref.lrt[0]), r_p = std::abs(a.lr_p / ref.lrt[2] - 1);
    std::printf(
        "%s vs R clmm: max |diff| coef %.1e, se %.1e, sd %.1e, logLik %.1e, LR %.1e, p (relative) "
        "%.1e, Wald CI %.1e, "
        "null coef %.1e, null sd %.1e; vs R tight: coef %.1e, sd %.1e, se %.1e\n",
        ref.file.c_str(), d_coef, d_se, d_sd, d_ll, d_lr, r_p, d_wald, d_null, d_null_sd,
        max_abs_diff(coef, ref.tight_coef.data()), max_abs_diff(sd, ref.tight_sd.data()),
        max_abs_diff(se, ref.tight_se.data()));
    EXPECT_LT(d_coef, 1e-4);
    EXPECT_LT(d_se, 1e-4);
    EXPECT_LT(d_sd, 1e-4);
    EXPECT_LT(d_ll, 1e-4);
    EXPECT_LT(d_lr, 1e-4);
    EXPECT_EQ(a.lr_df, ref.lrt[1]);
    EXPECT_LT(r_p, 1e-4);
    EXPECT_LT(d_wald, 1e-4);
    EXPECT_LT(d_null, 1e-4);
    EXPECT_LT(d_null_sd, 1e-4);
    EXPECT_LT(max_abs_diff(coef, ref.tight_coef.data()), 1e-4);
    EXPECT_LT(m.max_gradient, 1e-6);
  }
}

TEST(OrdinalModel, LogLikelihoodIsAtLeastRs) {
  // The Laplace objective is the same function in both; natlab's optimum is not below R's.
  for (const auto& ref : references()) {
    const OrdinalAnalysis a = fit(ref.file);
    EXPECT_GE(a.fit.log_likelihood, std::max(ref.loglik[0], ref.tight_loglik) - 1e-9) << ref.file;
    EXPECT_GE(a.null_fit.log_likelihood, ref.loglik[1] - 1e-9) << ref.file;
  }
}

TEST(OrdinalModel, BoundaryVarianceIsHeldOutOfTheHessian) {
  const OrdinalAnalysis a = fit("clmm-nearzero.tsv");
  EXPECT_TRUE(a.fit.participant_at_boundary);
  EXPECT_FALSE(a.fit.stimulus_at_boundary);
  EXPECT_LT(a.fit.sd_participant, 1e-4);
}

TEST(OrdinalModel, BothVariancesAtTheBoundary) {
  // The ANOVA tests' unbalanced.tsv (4 levels, 8 participants, 18 stimuli, dropped rows and n/a):
  // no participant or stimulus variation left, both SDs 0, both held out of the Hessian. R's
  // values: the last block of clmm_reference.txt (make_clmm_datasets.R's report("unbalanced.tsv")).
  const auto& ref = clmm_reference("unbalanced.tsv: 121 ratings, 8 participants, 18 stimuli");
  const auto& coef = ref.values("coef", 7);
  const auto& se = ref.values("se", 7);
  const OrdinalAnalysis a =
      analyze_ordinal(read_ratings({natlab::test::fixture("analysis/unbalanced.tsv")}),
                      {"Bln", "Gen", "Mix", "Orig"});
  std::vector<double> c = a.fit.thresholds, e = a.fit.threshold_se;
  c.insert(c.end(), a.fit.effects.begin(), a.fit.effects.end());
  e.insert(e.end(), a.fit.effect_se.begin(), a.fit.effect_se.end());
  ASSERT_EQ(c.size(), 7u);
  EXPECT_LT(max_abs_diff(c, coef.data()), 1e-4);
  EXPECT_LT(max_abs_diff(e, se.data()), 1e-4);
  EXPECT_EQ(ref.values("sd", 2), (std::vector<double>{0, 0}));  // R: ST 0, 0
  EXPECT_TRUE(a.fit.participant_at_boundary && a.fit.stimulus_at_boundary);
  EXPECT_NEAR(a.lr, ref.values("lrt", 3)[0], 1e-4);
  EXPECT_EQ(a.lr_df, ref.values("lrt", 3)[1]);
}

TEST(OrdinalModel, AnalyticGradientMatchesFiniteDifferences) {
  for (const char* file : {"clmm-balanced.tsv", "clmm-unbalanced.tsv"}) {
    const OrdinalData d = coded(file);
    for (bool fixed : {true, false}) {
      std::vector<double> par{-1.9, -0.4, 0.7, 2.0};
      if (fixed) par.insert(par.end(), {-0.5, 0.3});
      par.insert(par.end(), {0.6, 0.9});
      std::vector<double> g;
      clmm_objective(d, fixed, par, &g);
      for (std::size_t j = 0; j < par.size(); ++j) {
        const double h = 1e-5;
        std::vector<double> up = par, dn = par;
        up[j] += h;
        dn[j] -= h;
        const double fd =
            (clmm_objective(d, fixed, up, nullptr) - clmm_objective(d, fixed, dn, nullptr)) /
            (2 * h);
        EXPECT_NEAR(g[j], fd, 1e-5 * std::max(1.0, std::abs(fd)))
            << file << " parameter " << j << (fixed ? "" : " (null model)");
      }
    }
  }
}

TEST(OrdinalModel, ContrastsAreWaldOnTheLogOddsScale) {
  const OrdinalAnalysis a = fit("clmm-balanced.tsv");
  ASSERT_EQ(a.contrasts.size(), 3u);
  const auto& c = a.contrasts[2];  // Orig - Gen
  EXPECT_EQ(c.a, 2u);
  EXPECT_EQ(c.b, 1u);
  EXPECT_NEAR(c.estimate, a.fit.effects[1] - a.fit.effects[0], 1e-12);
  const int nf = 6;
  const double var = a.fit.vcov[4 * nf + 4] + a.fit.vcov[5 * nf + 5] - 2 * a.fit.vcov[4 * nf + 5];
  EXPECT_NEAR(c.se, std::sqrt(var), 1e-12);
  EXPECT_NEAR(c.lower, c.estimate - 1.959963984540054 * c.se, 1e-9);
  EXPECT_NEAR(c.odds_ratio, std::exp(c.estimate), 1e-12);
  EXPECT_NEAR(c.or_upper, std::exp(c.upper), 1e-12);
  EXPECT_GT(c.z, 0);
  EXPECT_LT(c.p, 1e-6);
}

RatingTable table_of(const std::vector<std::array<std::string, 4>>& rows) {
  RatingTable t;
  for (const auto& r : rows) {
    Rating x;
    x.participant = r[0];
    x.stimulus = r[1];
    x.group = r[2];
    x.value = std::stod(r[3]);
    t.rows.push_back(x);
  }
  return t;
}

// 4 participants x 6 stimuli (2 per level), ratings from a fixed pattern.
RatingTable small_study(int n_participants = 4, bool all_equal = false, bool gen_all_ones = false) {
  std::vector<std::array<std::string, 4>> rows;
  for (int p = 0; p < n_participants; ++p)
    for (int s = 0; s < 6; ++s) {
      const std::string level = kLevels[s / 2];
      int v = 1 + (p * 7 + s * 3) % 5;
      if (all_equal) v = 3;
      if (gen_all_ones && level == "Gen") v = 1;
      rows.push_back({"p" + std::to_string(p), "s" + std::to_string(s), level, std::to_string(v)});
    }
  return table_of(rows);
}

TEST(OrdinalModel, DataThatCannotSupportTheModelIsAClearError) {
  EXPECT_THROW_MSG(analyze_ordinal(small_study(4, true), kLevels),
                   "ordinal model: every rating is 3, so there is no threshold between rating "
                   "values to estimate");
  EXPECT_THROW_MSG(analyze_ordinal(small_study(2), kLevels),
                   "ordinal model: needs at least 3 participants (a random effect needs 3 levels, "
                   "as in R's clmm); got 2");
  EXPECT_THROW_MSG(analyze_ordinal(small_study(4), {"Bln"}),
                   "ordinal model: needs at least 2 levels, got 1");
  EXPECT_THROW_MSG(analyze_ordinal(small_study(4, false, true), kLevels),
                   "ordinal model: every rating of level 'Gen' is the lowest value, so its effect "
                   "has no finite estimate");
}

TEST(OrdinalModel, UnusedRatingValuesAreNamed) {
  // Ratings 2..4 only: thresholds 2|3 and 3|4, as R's ordered(rating); a note names 1 and 5.
  RatingTable t = small_study(5);
  for (auto& r : t.rows) r.value = std::min(4.0, std::max(2.0, r.value));
  const OrdinalAnalysis a = analyze_ordinal(t, kLevels);
  EXPECT_EQ(a.fit.thresholds.size(), 2u);
  ASSERT_EQ(a.notes.size(), 1u);
  EXPECT_NE(a.notes[0].find("rating value(s) 1, 5 of the 1\u20135 scale were never given"),
            std::string::npos)
      << a.notes[0];
}

}  // namespace
