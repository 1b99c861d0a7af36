#pragma once
// The ordinal mixed model of a naturalness study: a cumulative link mixed model (logit link) with
// crossed random intercepts for participants and stimuli, as R's
//   ordinal::clmm(ordered(rating) ~ category + (1 | participant) + (1 | stimulus), link = "logit")
// fits it: logit P(rating <= j) = theta_j - beta[category] - a[participant] - b[stimulus], with
// a ~ N(0, sd_participant^2), b ~ N(0, sd_stimulus^2), the first level as baseline (beta = 0).
// The likelihood integrates a and b out by the Laplace approximation (clmm's default, nAGQ = 1):
// an inner Newton finds the conditional modes, an outer quasi-Newton (BFGS, analytic gradient of
// the Laplace objective) the parameters, polished by Newton steps; standard errors come from the
// Hessian of the Laplace objective over thresholds, effects and SDs, as summary(clmm) gives them.
// The method and how it was checked against R: docs/analysis.md, "Ordinal mixed model".
#include <cstddef>
#include <string>
#include <vector>

#include "analysis/ratings.hpp"

namespace natlab::analysis {

// The model's input: every observation coded by index. Raw data; fit_clmm validates it.
struct OrdinalData {
  std::vector<int> y;            // response category 0..n_categories-1 (ordered)
  std::vector<int> level;        // fixed factor level 0..n_levels-1 (0: the baseline)
  std::vector<int> participant;  // 0..n_participants-1
  std::vector<int> stimulus;     // 0..n_stimuli-1
  int n_categories = 0, n_levels = 0, n_participants = 0, n_stimuli = 0;
};

struct ClmmOptions {
  bool fixed_effects = true;   // false: the null model, thresholds and random effects only
  int max_iterations = 500;    // outer BFGS iterations
  double gradient_tol = 1e-7;  // on max |gradient| of the Laplace objective
};

struct ClmmFit {
  std::vector<double> thresholds, threshold_se;  // theta_1..theta_{J-1} (boundary "j|j+1")
  std::vector<double> effects, effect_se;        // beta of levels 1..k-1 against level 0
  // Covariance of (thresholds, effects), row-major, size (J-1+k-1)^2; from the inverse Hessian.
  std::vector<double> vcov;
  double sd_participant = 0, sd_stimulus = 0;
  // An SD below 1e-3 is at the boundary: as clmm does, it is held fixed in the Hessian.
  bool participant_at_boundary = false, stimulus_at_boundary = false;
  double log_likelihood = 0;  // the Laplace approximation
  double max_gradient = 0;    // max |gradient| of -log likelihood at the estimate
  int iterations = 0;         // outer iterations
  int evaluations = 0;        // evaluations of the Laplace objective
  std::size_t n = 0;
  int n_parameters() const { return static_cast<int>(thresholds.size() + effects.size()) + 2; }
};

// Throws natlab::Error naming the problem: fewer than 2 response categories used, fewer than 3
// participants or stimuli (clmm needs 3 levels per grouping factor), fewer than 2 levels with
// fixed_effects, a code out of range, an empty level, or a fit that does not converge (e.g. a
// level rated only at one end of the scale, whose effect is infinite).
ClmmFit fit_clmm(const OrdinalData& data, const ClmmOptions& options = {});

// The Laplace objective (-log likelihood) and its gradient at parameters
// (thresholds, effects, sd_stimulus, sd_participant); for tests. Infinite where thresholds are
// not increasing.
double clmm_objective(const OrdinalData& data, bool fixed_effects, const std::vector<double>& par,
                      std::vector<double>* gradient);

// A contrast between two levels on the log-odds scale: estimate = beta_a - beta_b, so
// exp(estimate) is the odds ratio of a higher rating (above any threshold) for a against b.
struct OrdinalContrast {
  std::size_t a = 0, b = 0;
  double estimate = 0, se = 0, z = 0, p = 0;  // Wald z test, two-sided
  double lower = 0, upper = 0;                // Wald interval at OrdinalAnalysis::conf_level
  double odds_ratio = 0, or_lower = 0, or_upper = 0;
};

// The ordinal model of a study, as the report shows it.
struct OrdinalAnalysis {
  std::vector<double> rating_values;  // the response categories used, in order
  std::vector<std::string> levels;    // of the grouping column; levels[0] is the baseline
  ClmmFit fit, null_fit;              // with and without the grouping column
  double lr = 0, lr_df = 0,
         lr_p = 0;  // likelihood-ratio test of the grouping column, as anova(m0, m)
  double conf_level = 0.95;
  std::vector<OrdinalContrast>
      contrasts;                   // every pair, in Tukey's order (1,0), (2,0), ..., (2,1), ...
  std::vector<std::string> notes;  // e.g. a rating value of the scale that nobody used
};

// natlab analyze fits the ordinal model for up to this many levels (each adds a parameter to a
// dense quasi-Newton fit and its finite-difference Hessian); beyond, the report says so.
constexpr std::size_t max_ordinal_levels = 30;

// Fits both models to the rows of `table` whose group is one of `levels` (in that order).
// `scale_min`..`scale_max` is the rating scale, to name unused values. Throws natlab::Error
// when the data cannot support the model (see fit_clmm; also all ratings equal).
OrdinalAnalysis analyze_ordinal(const RatingTable& table, const std::vector<std::string>& levels,
                                double conf_level = 0.95, int scale_min = 1, int scale_max = 5);

}  // namespace natlab::analysis
