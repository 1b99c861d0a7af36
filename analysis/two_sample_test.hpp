#pragma once
// A classifier two-sample test: can a classifier tell two groups of samples (the stimuli of two
// categories, each a row of features) apart better than chance? (Lopez-Paz & Oquab, "Revisiting
// classifier two-sample tests", 2017.) docs/stimulus-check.md explains how to read it.
//
// The classifier is L2-regularised logistic regression on standardised features (each feature
// centred and divided by its standard deviation over the training part), fitted by Newton's
// method (IRLS). It minimises
//     sum_i [ log(1 + exp(eta_i)) - y_i eta_i ] + lambda / 2 * |beta|^2,   eta_i = b0 + x_i . beta
// with the intercept b0 not penalised; this is scikit-learn's LogisticRegression(C = 1 / lambda,
// penalty = "l2") and glmnet's ridge (alpha = 0) at lambda_glmnet = lambda / n.
//
// The test: stratified k-fold cross-validation, repeated with reshuffled folds; each repeat gives
// an out-of-fold AUC (Mann-Whitney: the probability that a sample of group A scores above one of
// group B, ties half). The reported AUC is the mean over repeats; its 95 % interval is a
// percentile bootstrap over samples (resampled within each group) of the AUC of each sample's
// out-of-fold score averaged over repeats. 0.5: the groups cannot be told apart; 1: always.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace natlab::analysis {

using FeatureRows = std::vector<std::vector<double>>;  // one row of features per sample

// lambda of the check (on standardised features): strong enough that a perfectly separable pair
// of groups still has a unique, finite fit, weak enough that one informative feature of 90 wins.
inline constexpr double kDefaultLambda = 1.0;

struct LogisticModel {
  double intercept = 0;
  std::vector<double> coefficients;  // per feature, on the scale of the features given
  int iterations = 0;
  double score(const std::vector<double>& x) const;  // the linear predictor eta
};

// Fits the penalised logistic regression above to rows `x` and labels `y` (0 or 1) as given (no
// standardisation here). Throws natlab::Error when the rows are empty or ragged, a label is not 0
// or 1, lambda <= 0, or Newton's method does not converge in 100 steps.
LogisticModel fit_logistic_l2(const FeatureRows& x, const std::vector<int>& y, double lambda);

// Column means and population standard deviations (divisor n), as scikit-learn's StandardScaler;
// a constant column gets scale 1.
struct Standardiser {
  std::vector<double> mean, scale;
  static Standardiser fit(const FeatureRows& x);
  std::vector<double> apply(const std::vector<double>& row) const;
  FeatureRows apply(const FeatureRows& rows) const;
};

// The Mann-Whitney AUC: P(a > b) + P(a = b) / 2 over all pairs. NaN when a group is empty.
double mann_whitney_auc(const std::vector<double>& a, const std::vector<double>& b);

struct TwoSampleOptions {
  int folds = 5;
  int repeats = 10;
  std::uint64_t seed = 1;
  double lambda = kDefaultLambda;
  int bootstrap = 2000;  // resamples for the interval
};

// One feature on its own.
struct FeatureSeparation {
  double auc = 0.5;     // P(a > b): above 0.5 the feature is higher in group A
  double folded = 0.5;  // max(auc, 1 - auc): 0.5 no information, 1 perfect separation
  int direction = 0;    // +1 higher in A, -1 lower in A, 0 neither
  double median_a = 0, median_b = 0;
  double effect = 0;  // Cohen's d, (mean A - mean B) / pooled standard deviation
};

struct TwoSampleResult {
  int n_a = 0, n_b = 0, folds = 0, repeats = 0;
  double lambda = 0;
  double auc = 0.5;                     // mean out-of-fold AUC over repeats
  double auc_min = 0.5, auc_max = 0.5;  // over repeats
  double ci_low = 0.5, ci_high = 0.5;   // bootstrap 95 % interval (see above)
  std::vector<double> repeat_aucs;
  std::vector<FeatureSeparation> features;  // in the order of the columns
  std::vector<std::size_t> ranking;  // columns by folded AUC, then |effect|, most separating first
  LogisticModel model;  // fitted to all samples, on standardised features (A = 1, B = 0)
};

// Throws natlab::Error when a group has fewer than 2 samples, the rows differ in length, or the
// options are out of range (folds < 2, repeats < 1, bootstrap < 0). With fewer samples in a group
// than folds, the folds are as many as that group's samples.
TwoSampleResult classifier_two_sample_test(const FeatureRows& a, const FeatureRows& b,
                                           const TwoSampleOptions& options = {});

}  // namespace natlab::analysis
