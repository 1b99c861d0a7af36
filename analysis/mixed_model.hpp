#pragma once
// The linear mixed model of a naturalness study, as R's lme4 + lmerTest + emmeans compute it:
//
//   rating ~ category + (1 | participant) + (1 | stimulus)                      (default)
//   rating ~ category + (1 + category | participant) + (1 | stimulus)           (random_slopes)
//
// fitted by REML in lme4's formulation (Bates, Maechler, Bolker & Walker 2015): the profiled REML
// deviance as a function of the relative covariance factors theta, minimised by NLopt's BOBYQA
// with lme4's settings (nloptwrap: xtol_abs 1e-8, ftol_abs 1e-8, nloptr's xtol_rel 1e-4, start
// at theta = 1 on the diagonal, 0 off it; lme4's restart at the edge and boundary check). The F
// test of category (lmerTest::anova, Satterthwaite df) and the df of every contrast use lmerTest's
// method to the letter: numDeriv's Richardson Hessian of the deviance in (theta, sigma) and
// Jacobian of cov(beta). Pairwise contrasts are emmeans(m, pairwise ~ category) with
// lmer.df = "satterthwaite" and the Tukey adjustment ptukey(sqrt(2) |t|, k, df).
// Fixed effects use treatment contrasts with the first level as the reference (R's default).
#include <string>
#include <vector>

#include "analysis/ratings.hpp"

namespace natlab::analysis {

struct LmmOptions {
  bool random_slopes = false;   // (1 + by | participant) instead of (1 | participant)
  double singular_tol = 1e-4;   // lme4's isSingular(tol): some theta with lower bound 0 below it
  std::string by = "category";  // the name of the grouping column, for the coefficient names
  // The optimiser's stopping rules, lme4's defaults (nloptwrap; xtol_rel is nloptr's default).
  // lme4's answer is only as exact as they make it (about 1e-5 relative in the SDs); smaller
  // values find the optimum itself, as lmerControl(optCtrl = list(...)) does in R.
  double xtol_rel = 1e-4, xtol_abs = 1e-8, ftol_abs = 1e-8;
  // Models of intercepts follow lme4's optimiser path step by step (same start, same BOBYQA),
  // and so land where lmer does, to ~1e-9. With random slopes the 7-parameter path drifts from
  // lme4's through rounding in the last digit after some 40 steps and stops elsewhere within
  // the tolerance; there natlab goes on to the optimum itself (BOBYQA again from where it
  // stopped, xtol 1e-13, ftol 1e-14), which lmer reports with those optCtrl settings.
  bool polish_slopes = true;
};

struct LmmFixedEffect {
  std::string name;                                   // R's: "(Intercept)", "categoryGen", ...
  double estimate = 0, se = 0, df = 0, t = 0, p = 0;  // df: Satterthwaite (lmerTest's summary)
};

// A row of R's as.data.frame(VarCorr(m)): a variance (var2 empty) or a covariance.
struct LmmVarianceComponent {
  std::string group;       // "participant", "stimulus", "Residual"
  std::string var1, var2;  // "(Intercept)", "categoryGen"; var2 "" for a variance
  double vcov = 0;         // variance or covariance
  double sdcor = 0;        // standard deviation or correlation
};

struct
    LmmFTest {  // lmerTest::anova(m): type III (for one factor the same as type I), Satterthwaite
  double sum_sq = 0, mean_sq = 0, num_df = 0, den_df = 0, f = 0, p = 0;
};

struct LmmMean {  // emmeans: the estimated mean of a level
  std::string level;
  double emmean = 0, se = 0, df = 0, lower = 0, upper = 0;  // 95 % CI with the t quantile at df
};

struct LmmContrast {  // emmeans pairwise: level a - level b, a before b in level order
  std::size_t a = 0, b = 0;
  double estimate = 0, se = 0, df = 0, t = 0, p = 0;  // p: Tukey-adjusted over all pairs
};

struct LinearMixedModel {
  std::string formula;  // as R writes it
  std::vector<std::string> levels;
  std::size_t n_obs = 0, n_participants = 0, n_stimuli = 0;
  // lme4's order: the terms by decreasing number of levels (when the later one has more), each
  // term's lower-triangular factor column by column.
  std::vector<double> theta, lower;
  std::vector<std::string>
      theta_names;   // "stimulus.(Intercept)", "participant.categoryGen.(Intercept)", ...
  double reml = 0;   // REML criterion at the optimum (R's REMLcrit)
  double sigma = 0;  // residual standard deviation
  bool singular = false;
  std::vector<std::string> singular_terms;  // the theta names below the tolerance
  int evaluations = 0;                      // deviance evaluations of the optimiser
  std::vector<LmmFixedEffect> fixed;
  std::vector<LmmVarianceComponent> variances;  // by term in theta order, then Residual
  LmmFTest anova;
  std::vector<LmmMean> means;
  std::vector<LmmContrast> contrasts;  // R's order: (0,1), (0,2), ..., (1,2), ...
  std::vector<std::string> warnings;   // the optimiser's or lmerTest's Hessian warnings
};

// natlab analyze fits the model for up to this many levels, with random slopes for up to
// max_lmm_slope_levels (a K x K covariance matrix per participant: K (K + 1) / 2 parameters).
inline constexpr std::size_t max_lmm_levels = 30;
inline constexpr std::size_t max_lmm_slope_levels = 6;

// `levels`: the levels of the grouping factor in order (the first is the reference); every row's
// group must be one of them. Throws natlab::Error naming why the data cannot support the model:
// fewer than 2 levels, ratings from 1 participant, 1 stimulus per level, all ratings equal, no
// more ratings than random effects.
LinearMixedModel fit_lmm(const RatingTable& table, const std::vector<std::string>& levels,
                         const LmmOptions& options = {});

std::string lmm_formula(const std::string& by, bool random_slopes);

}  // namespace natlab::analysis
