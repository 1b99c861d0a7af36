// Power by simulation (analysis/power.hpp): where an exact answer exists — the one-way ANOVA on
// continuous ratings with only residual noise — the simulated power must agree with the
// noncentral-F power within Monte Carlo error; the noncentral-F power itself against R 4.2.2.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "analysis/power.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;

PowerDesign small_design(bool discrete) {
  PowerDesign d;
  d.levels = {"Bln", "Gen", "Orig"};
  d.stimuli = {5, 5, 5};
  d.repetitions = 2;
  d.discrete = discrete;
  return d;
}

TEST(Power, NoncentralFMatchesR) {
  // R: n <- c(40, 40, 40); mu <- c(3.0, 2.7, 3.1); lam <- sum(n * (mu - sum(n * mu) / sum(n))^2) / 1^2
  //    pf(qf(0.95, 2, 117), 2, 117, ncp = lam, lower.tail = FALSE)   # lam = 3.4666666666666650: 0.35758667951062456
  // R's pnf (pnbeta, AS 226 with errmax 1e-9) is 3e-10 off here; the Poisson mixture of the noncentral F,
  //    y <- 2 * x / (2 * x + 117), x <- qf(0.95, 2, 117); k <- 0:200
  //    sum(dpois(k, lam / 2) * pbeta(y, 1 + k, 117 / 2, lower.tail = FALSE))              # 0.35758667920224207
  // agrees with Boost.Math to 1e-16.
  EXPECT_NEAR(anova_power({40, 40, 40}, {3.0, 2.7, 3.1}, 1.0, 0.05), 0.35758667920224207, 1e-13);
  EXPECT_NEAR(anova_power({40, 40, 40}, {3.0, 2.7, 3.1}, 1.0, 0.05), 0.35758667951062456,
              1e-9);  // R's pf
  // the same with n <- c(20, 20, 20): lam = 1.7333333333333325, df2 = 57; pf: 0.19189413762763927
  EXPECT_NEAR(anova_power({20, 20, 20}, {3.0, 2.7, 3.1}, 1.0, 0.05), 0.19189413759862015,
              1e-13);  // its Poisson mixture
  EXPECT_NEAR(anova_power({20, 20, 20}, {3.0, 2.7, 3.1}, 1.0, 0.05), 0.19189413762763927,
              1e-9);  // R's pf
  EXPECT_NEAR(anova_power({20, 20, 20}, {3, 3, 3}, 1.0, 0.05), 0.05, 1e-12);
}

TEST(Power, SimulatedAnovaPowerAgreesWithNoncentralF) {
  PowerEffects e;
  e.means = {3.0, 2.7, 3.1};
  e.sd_residual = 1.0;
  PowerOptions o;
  o.participants = {2, 4, 8};  // 20, 40, 80 ratings per level
  o.simulations = 4000;
  o.seed = 11;
  o.threads = 2;
  const PowerResult r = simulate_power(small_design(false), e, o);
  ASSERT_EQ(r.points.size(), 3u);
  for (const auto& p : r.points) {
    ASSERT_TRUE(std::isfinite(p.anova_exact));
    const double se = power_mc_se(p.anova_exact, o.simulations);
    std::printf(
        "%d participants (%ld ratings): simulated ANOVA power %.4f, noncentral F %.4f, MC SE %.4f, "
        "z = %.2f\n",
        p.participants, p.n_ratings, p.anova, p.anova_exact, se, (p.anova - p.anova_exact) / se);
    EXPECT_LT(std::abs(p.anova - p.anova_exact), 4 * se) << p.participants << " participants";
  }
  EXPECT_NEAR(r.points[1].anova_exact, 0.35758667920224207, 1e-13);  // the series value above
}

TEST(Power, WithoutAnEffectTheAnovaRejectsAtAlpha) {
  PowerEffects e;
  e.means = {3, 3, 3};
  PowerOptions o;
  o.participants = {3};
  o.simulations = 4000;
  o.anova = true;
  const PowerResult r = simulate_power(small_design(false), e, o);
  EXPECT_LT(std::abs(r.points[0].anova - 0.05), 4 * power_mc_se(0.05, o.simulations));
  EXPECT_NEAR(r.points[0].anova_exact, 0.05, 1e-12);
}

TEST(Power, SameSeedSameResultWhateverTheThreads) {
  PowerEffects e;
  e.means = {3.2, 2.4, 3.4};
  e.sd_participant = 0.5;
  e.sd_stimulus = 0.4;
  PowerOptions o;
  o.participants = {3, 6};
  o.simulations = 300;
  o.threads = 1;
  const PowerResult a = simulate_power(small_design(true), e, o);
  o.threads = 3;
  const PowerResult b = simulate_power(small_design(true), e, o);
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    EXPECT_EQ(a.points[i].anova, b.points[i].anova);
    EXPECT_EQ(a.points[i].tukey, b.points[i].tukey);
    EXPECT_TRUE(std::isnan(a.points[i].anova_exact));  // discrete ratings: no exact answer
  }
  EXPECT_GT(a.points[1].tukey[0],
            a.points[0].tukey[0] - 0.05);  // Gen-Bln: more participants, no less power
  EXPECT_FALSE(a.notes.empty());           // the ANOVA's independence caveat
}

TEST(Power, OrdinalModelPower) {
  PowerEffects e;
  e.means = {3.2, 2.2, 3.4};
  e.sd_participant = 0.5;
  e.sd_stimulus = 0.3;
  PowerOptions o;
  o.participants = {4};
  o.simulations = 20;
  o.clmm = true;
  long calls = 0;
  o.progress = [&](long done, long total) {
    ++calls;
    EXPECT_LE(done, total);
  };
  const PowerResult r = simulate_power(small_design(true), e, o);
  EXPECT_EQ(calls, 20);
  EXPECT_GE(r.points[0].clmm, 0.5);  // a large effect: most of the 20 studies find it
  EXPECT_LE(r.points[0].clmm, 1.0);
  o.clmm = true;
  EXPECT_THROW_MSG(simulate_power(small_design(false), e, o),
                   "power: the ordinal model (clmm) needs whole-number ratings, not --continuous");
}

TEST(Power, LinearMixedModelKeepsAlphaWhereTheAnovaDoesNot) {
  // No effect, but stimuli vary: the ANOVA on single ratings takes the stimulus variation for a
  // category effect; the linear mixed model (stimulus as a random factor) does not.
  PowerEffects e;
  e.means = {3, 3, 3};
  e.sd_participant = 0.3;
  e.sd_stimulus = 0.6;
  PowerOptions o;
  o.participants = {4};
  o.simulations = 300;
  o.lmm = true;
  o.threads = 2;
  const PowerResult r = simulate_power(small_design(false), e, o);
  const PowerPoint& p = r.points[0];
  std::printf(
      "no effect, stimulus SD 0.6: ANOVA rejects %.3f, LMM %.3f (alpha 0.05, %ld studies)\n",
      p.anova, p.lmm, o.simulations);
  EXPECT_EQ(p.lmm_failed, 0);
  EXPECT_LT(p.lmm, 0.05 + 4 * power_mc_se(0.05, o.simulations));
  EXPECT_GT(p.anova, 0.2);
}

TEST(Power, BadInputIsAClearError) {
  PowerEffects e;
  e.means = {3, 3, 3};
  PowerOptions o;
  o.participants = {};
  EXPECT_THROW_MSG(simulate_power(small_design(true), e, o),
                   "power: the list of participant numbers is empty");
  o.participants = {5};
  o.simulations = 0;
  EXPECT_THROW_MSG(simulate_power(small_design(true), e, o),
                   "power: the number of simulations must be at least 1, not 0");
  o.simulations = 10;
  o.participants = {1};
  EXPECT_THROW_MSG(simulate_power(small_design(true), e, o),
                   "power: a study needs at least 2 participants, not 1");
  o.participants = {5};
  e.sd_stimulus = -1;
  EXPECT_THROW_MSG(simulate_power(small_design(true), e, o),
                   "power: the stimulus SD must be a finite number >= 0");
  e.sd_stimulus = 0;
  PowerDesign d = small_design(true);
  d.stimuli[1] = 0;
  EXPECT_THROW_MSG(simulate_power(d, e, o), "power: level 'Gen' has no stimuli");
}

TEST(Power, WritesJsonCsvAndFigure) {
  PowerEffects e;
  e.means = {3.2, 2.4, 3.4};
  PowerOptions o;
  o.participants = {3, 6};
  o.simulations = 50;
  const PowerResult r = simulate_power(small_design(true), e, o);
  natlab::test::TempDir dir;
  const auto files = write_power_report(r, dir.path.string());
  EXPECT_EQ(files.size(), 4u);
  for (const char* f : {"power.json", "power.csv", "power.svg", "power.png"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  const auto j = to_json(r);
  EXPECT_EQ(j["format"], "natlab-power-results");
  EXPECT_EQ(j["points"].size(), 2u);
  EXPECT_EQ(j["points"][0]["tukey"][0]["a"], "Gen");
}

}  // namespace
