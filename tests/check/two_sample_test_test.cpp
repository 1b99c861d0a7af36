// The classifier two-sample test (analysis/two_sample_test.hpp): the penalised logistic
// regression against scikit-learn (tests/data/analysis/logistic_l2_reference.txt, written by
// logistic_l2.py beside it), the Mann-Whitney AUC, and the test's behaviour on known groups.
#include "analysis/two_sample_test.hpp"

#include <random>

#include "analysis/r_reference.hpp"
#include "test_support.hpp"

namespace natlab::analysis {
namespace {

struct Data {
  FeatureRows x;
  std::vector<int> y;
};

Data columns(const test::RBlock& b, int features, std::size_t n) {
  Data d;
  d.x.assign(n, std::vector<double>(static_cast<std::size_t>(features)));
  for (int j = 0; j < features; ++j) {
    const auto& col = b.values("x" + std::to_string(j + 1), n);
    for (std::size_t i = 0; i < n; ++i) d.x[i][static_cast<std::size_t>(j)] = col[i];
  }
  for (double v : b.values("y", n)) d.y.push_back(static_cast<int>(v));
  return d;
}

TEST(TwoSampleTest, LogisticRegressionMatchesScikitLearn) {
  const auto ref = test::RReference::read("logistic_l2_reference.txt");
  for (auto [title, p, n] : {std::tuple{"overlapping", 3, 40u}, {"separable", 2, 24u}}) {
    const auto& b = ref.block(title);
    const Data d = columns(b, p, n);
    const Standardiser st = Standardiser::fit(d.x);
    const LogisticModel m = fit_logistic_l2(st.apply(d.x), d.y, 1.0 / b.value("C"));
    EXPECT_NEAR(m.intercept, b.value("intercept"), 1e-7) << title;
    const auto& coef = b.values("coefficients", static_cast<std::size_t>(p));
    for (int j = 0; j < p; ++j)
      EXPECT_NEAR(m.coefficients[static_cast<std::size_t>(j)], coef[static_cast<std::size_t>(j)],
                  1e-7)
          << title << " coefficient " << j;
    std::vector<double> pos, neg;
    for (std::size_t i = 0; i < n; ++i) (d.y[i] ? pos : neg).push_back(m.score(st.apply(d.x[i])));
    EXPECT_NEAR(mann_whitney_auc(pos, neg), b.value("auc"), 1e-12) << title;
  }
}

TEST(TwoSampleTest, AucCountsTiesHalf) {
  const auto ref = test::RReference::read("logistic_l2_reference.txt");
  const auto& b = ref.block("ties");
  const auto& s = b.values("scores", 10);
  const auto& l = b.values("labels", 10);
  std::vector<double> pos, neg;
  for (std::size_t i = 0; i < 10; ++i) (l[i] > 0 ? pos : neg).push_back(s[i]);
  EXPECT_DOUBLE_EQ(mann_whitney_auc(pos, neg), b.value("auc"));
  EXPECT_DOUBLE_EQ(mann_whitney_auc({1, 2}, {1, 2}), 0.5);
}

FeatureRows gaussian_rows(std::size_t n, std::size_t p, double shift, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0, 1);
  FeatureRows rows(n, std::vector<double>(p));
  for (auto& r : rows) {
    for (double& v : r) v = z(rng);
    r[2] += shift;  // only feature 2 differs between groups
  }
  return rows;
}

TEST(TwoSampleTest, FindsTheOneInformativeFeature) {
  std::mt19937_64 rng(3);
  const FeatureRows a = gaussian_rows(40, 30, 3.0, rng), b = gaussian_rows(40, 30, 0.0, rng);
  const TwoSampleResult r = classifier_two_sample_test(a, b);
  EXPECT_GT(r.auc, 0.9);
  EXPECT_GT(r.ci_low, 0.8);
  EXPECT_LE(r.ci_high, 1.0);
  EXPECT_EQ(r.ranking[0], 2u);
  EXPECT_EQ(r.features[2].direction, 1);
  EXPECT_GT(r.features[2].folded, 0.95);
  EXPECT_EQ(r.repeat_aucs.size(), 10u);
}

TEST(TwoSampleTest, SameDistributionStaysNearChance) {
  std::mt19937_64 rng(5);
  const FeatureRows a = gaussian_rows(60, 30, 0.0, rng), b = gaussian_rows(60, 30, 0.0, rng);
  const TwoSampleResult r = classifier_two_sample_test(a, b);
  EXPECT_NEAR(r.auc, 0.5, 0.15);
  EXPECT_LT(r.ci_low, 0.5 + 0.05);
}

TEST(TwoSampleTest, SameSeedSameResult) {
  std::mt19937_64 rng(9);
  const FeatureRows a = gaussian_rows(20, 5, 0.5, rng), b = gaussian_rows(20, 5, 0.0, rng);
  EXPECT_EQ(classifier_two_sample_test(a, b).repeat_aucs,
            classifier_two_sample_test(a, b).repeat_aucs);
}

TEST(TwoSampleTest, RejectsTooFewSamples) {
  EXPECT_THROW_MSG(classifier_two_sample_test({{1.0}}, {{2.0}, {3.0}}),
                   "two-sample test: each group needs at least 2 samples, not 1 and 2");
}

}  // namespace
}  // namespace natlab::analysis
