// The ordinal mixed model (analysis/ordinal_model.hpp) against R 4.2.2's ordinal::clmm
// (r-cran-ordinal 2022.11.16). The data sets clmm-*.tsv and the values below were printed by
// tests/data/analysis/make_clmm_datasets.R (its output: clmm_reference.txt); in R, per data set:
//   library(ordinal)
//   d <- read.delim("clmm-balanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]
//   d$category <- factor(d$category)
//   m  <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d, link = "logit")
//   m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = d, link = "logit")
//   summary(m)$coefficients[, c("Estimate", "Std. Error")]; unlist(m$ST); logLik(m); logLik(m0)
//   anova(m0, m)    # LR.stat, df, Pr(>Chisq)
//   confint(m)      # Wald, for categoryGen and categoryOrig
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
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

struct ClmmReference {
  std::string file;
  std::array<double, 6> coef, se;  // 1|2, 2|3, 3|4, 4|5, categoryGen, categoryOrig
  std::array<double, 2> sd;        // stimulus, participant
  std::array<double, 2> loglik;    // m, m0
  std::array<double, 3> lrt;       // LR.stat, df, Pr(>Chisq)
  std::array<double, 4> null_coef;
  std::array<double, 2> null_sd;
  std::array<double, 6> tight_coef, tight_se;
  std::array<double, 2> tight_sd;
  double tight_loglik;
  std::array<double, 4> wald;  // Gen lower, upper, Orig lower, upper
};

std::vector<ClmmReference> references() {
  std::vector<ClmmReference> r(3);
  // clmm-balanced.tsv: 1350 ratings, 10 participants, 45 stimuli (15 per category), 3 repetitions.
  r[0].file = "clmm-balanced.tsv";
  r[0].coef = {-1.58466192182268628, -0.27794968979927770, 0.85669777875376707,
               2.21904216478126726,  -0.68423198201235746, 0.60252570078198575};
  r[0].se = {0.27507046012497371, 0.27138719068640194, 0.27241365477937074,
             0.27987740826237067, 0.20121525616330938, 0.20073971858221570};
  r[0].sd = {0.43875799071736349, 0.72507140813352278};
  r[0].loglik = {-2007.1674474763731, -2021.8427334670002};
  r[0].lrt = {2.9350571981254234e+01, 2.0000000000000000e+00, 4.2325712137069495e-07};
  r[0].null_coef = {-1.55664210527235070, -0.25091003498977960, 0.88244383109030444,
                    2.24511059163372950};
  r[0].null_sd = {0.68926939558953160, 0.72868436251383184};
  r[0].tight_coef = {-1.58464814799149001, -0.27793577831250976, 0.85670413742065343,
                     2.21906029218581491,  -0.68422908258732862, 0.60252610624228176};
  r[0].tight_se = {0.26961583628804292, 0.26568166902847790, 0.26647418903664094,
                   0.27394308869726175, 0.20045064955866065, 0.19981700697251539};
  r[0].tight_sd = {0.43876410973012631, 0.72506923607602913};
  r[0].tight_loglik = -2007.1674474664367;
  r[0].wald = {-1.07860663723244476, -0.28985732679227005, 0.20908308209413723,
               0.99596831946983433};
  // clmm-unbalanced.tsv: 766 ratings (40 n/a, 60 rows dropped), 12 participants, 12/15/9 stimuli, 2 repetitions.
  r[1].file = "clmm-unbalanced.tsv";
  r[1].coef = {-2.01019986117503668, -0.54778460087832026, 0.64385552056167450,
               2.07705685143544061,  -1.48137696374954708, 0.51728939428564347};
  r[1].se = {0.30109602650252154, 0.29107538404167399, 0.29147506840402354,
             0.30548864533336489, 0.31508947723724073, 0.35447825824579365};
  r[1].sd = {0.69708862563790974, 0.59052863143812573};
  r[1].loglik = {-1099.3098301356424, -1113.1491372029020};
  r[1].lrt = {2.7678614134519194e+01, 2.0000000000000000e+00, 9.7648439503957267e-07};
  r[1].null_coef = {-1.518388387298263309, -0.052369078756094339, 1.135418083978054549,
                    2.561586316953430309};
  r[1].null_sd = {1.11385239062291341, 0.59710818459592441};
  r[1].tight_coef = {-2.01020293396174976, -0.54778804949227811, 0.64386040229250963,
                     2.07705480325600789,  -1.48138272017782713, 0.51728598396642000};
  r[1].tight_se = {0.30109123744732119, 0.29107062382185095, 0.29147034525877946,
                   0.30548394853766525, 0.31508592394631396, 0.35447496975544762};
  r[1].tight_sd = {0.69708566267282779, 0.59052605323665697};
  r[1].tight_loglik = -1099.3098300876809;
  r[1].wald = {-2.09894099104209175, -0.86381293645700219, -0.17747522517860037,
               1.21205401374988719};
  // clmm-nearzero.tsv: 1350 ratings, 10 participants, 45 stimuli; no participant effect in the
  // data, so its SD is at the boundary (R: 1.0e-05, clmm leaves it out of the Hessian below 1e-3).
  r[2].file = "clmm-nearzero.tsv";
  r[2].coef = {-2.01950739568124726, -0.75062455541096529, 0.45850716290023963,
               1.66610921522991040,  -0.81117932450038710, 0.28175317867772515};
  r[2].se = {0.17411520152034757, 0.16446748015719972, 0.16344581647065862,
             0.17090181494282980, 0.22765603427467968, 0.22704002851757246};
  r[2].sd = {5.2813321682680769e-01, 1.0220167635719893e-05};
  r[2].loglik = {-2078.1243674156804, -2088.1213985582585};
  r[2].lrt = {1.9994062285156360e+01, 2.0000000000000000e+00, 4.5534915959147574e-05};
  r[2].null_coef = {-1.84200061586310038, -0.57327889969772716, 0.63698793817489729,
                    1.84485354057733208};
  r[2].null_sd = {7.0355789423017445e-01, 5.2964449691678944e-06};
  r[2].tight_coef = {-2.01950684300879146, -0.75062477127238836, 0.45850506173252492,
                     1.66609940979253968,  -0.81119358808337461, 0.28172948774324069};
  r[2].tight_se = {0.17411309307201628, 0.16446524699559792, 0.16344359713749795,
                   0.17089960923785269, 0.22765341931162897, 0.22703637320188663};
  r[2].tight_sd = {5.2812565510300036e-01, 2.1095505227476311e-06};
  r[2].tight_loglik = -2078.1243674338562;
  r[2].wald = {-1.25737695254197535, -0.36498169645879891, -0.16323710026566357,
               0.72674345762111381};
  return r;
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
  // no participant or stimulus variation left, both SDs 0, both held out of the Hessian.
  //   d <- read.delim("unbalanced.tsv", na.strings = "n/a"); d <- d[!is.na(d$rating), ]; d$category <- factor(d$category)
  //   m <- clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), data = d)
  //   m0 <- clmm(ordered(rating) ~ 1 + (1 | participant) + (1 | stimulus), data = d)
  //   summary(m)$coefficients[, 1:2]; unlist(m$ST); 2 * (logLik(m) - logLik(m0))
  const std::array<double, 7> coef{-2.0166908669, 0.5110847998, 1.9203157929, 3.7807371335,
                                   0.3854577093,  1.4320296259, 2.4120719960};
  const std::array<double, 7> se{0.4492368893, 0.3367802673, 0.3835374190, 0.4822323428,
                                 0.4990499052, 0.5351821885, 0.4680303105};
  const OrdinalAnalysis a =
      analyze_ordinal(read_ratings({natlab::test::fixture("analysis/unbalanced.tsv")}),
                      {"Bln", "Gen", "Mix", "Orig"});
  std::vector<double> c = a.fit.thresholds, e = a.fit.threshold_se;
  c.insert(c.end(), a.fit.effects.begin(), a.fit.effects.end());
  e.insert(e.end(), a.fit.effect_se.begin(), a.fit.effect_se.end());
  ASSERT_EQ(c.size(), 7u);
  EXPECT_LT(max_abs_diff(c, coef.data()), 1e-4);
  EXPECT_LT(max_abs_diff(e, se.data()), 1e-4);
  EXPECT_TRUE(a.fit.participant_at_boundary && a.fit.stimulus_at_boundary);  // R: ST 0, 0
  EXPECT_NEAR(a.lr, 24.38395333, 1e-4);
  EXPECT_EQ(a.lr_df, 3);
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
