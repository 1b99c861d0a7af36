#include "analysis/two_sample_test.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <string>

#include <Eigen/Dense>

#include "core/error.hpp"

namespace natlab::analysis {

namespace {

// log(1 + exp(t)) without overflow.
double softplus(double t) { return t > 0 ? t + std::log1p(std::exp(-t)) : std::log1p(std::exp(t)); }

double sigmoid(double t) {
  if (t >= 0) return 1 / (1 + std::exp(-t));
  const double e = std::exp(t);
  return e / (1 + e);
}

double objective(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& beta,
                 double lambda) {
  const Eigen::VectorXd eta = x * beta;
  double f = 0;
  for (Eigen::Index i = 0; i < eta.size(); ++i) f += softplus(eta(i)) - y(i) * eta(i);
  return f + 0.5 * lambda * beta.tail(beta.size() - 1).squaredNorm();
}

// Uniform integer below n from a fully specified generator (std::uniform_int_distribution is
// not), so a seed gives the same folds everywhere.
std::size_t below(std::mt19937_64& rng, std::size_t n) {
  return static_cast<std::size_t>(rng() % n);
}

void shuffle(std::vector<std::size_t>& v, std::mt19937_64& rng) {
  for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[below(rng, i)]);
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

FeatureSeparation separation(const FeatureRows& a, const FeatureRows& b, std::size_t col) {
  std::vector<double> va, vb;
  for (const auto& r : a) va.push_back(r[col]);
  for (const auto& r : b) vb.push_back(r[col]);
  FeatureSeparation s;
  s.auc = mann_whitney_auc(va, vb);
  s.folded = std::max(s.auc, 1 - s.auc);
  s.direction = s.auc > 0.5 ? 1 : s.auc < 0.5 ? -1 : 0;
  s.median_a = median_of(va), s.median_b = median_of(vb);
  auto moments = [](const std::vector<double>& v, double& mean, double& ss) {
    mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
    ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
  };
  double ma, sa, mb, sb;
  moments(va, ma, sa);
  moments(vb, mb, sb);
  const double pooled = std::sqrt((sa + sb) / static_cast<double>(va.size() + vb.size() - 2));
  // A feature constant within both groups but different between them separates perfectly.
  s.effect = pooled > 0 ? (ma - mb) / pooled : (ma == mb ? 0 : std::copysign(1e9, ma - mb));
  return s;
}

// One repeat of stratified k-fold cross-validation: each sample's out-of-fold score.
std::vector<double> out_of_fold_scores(const FeatureRows& rows, const std::vector<int>& y,
                                       int folds, double lambda, std::mt19937_64& rng) {
  std::vector<int> fold(rows.size());
  for (int label = 0; label < 2; ++label) {
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (y[i] == label) idx.push_back(i);
    shuffle(idx, rng);
    for (std::size_t k = 0; k < idx.size(); ++k) fold[idx[k]] = static_cast<int>(k) % folds;
  }
  std::vector<double> score(rows.size());
  for (int f = 0; f < folds; ++f) {
    FeatureRows train;
    std::vector<int> train_y;
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (fold[i] != f) train.push_back(rows[i]), train_y.push_back(y[i]);
    const Standardiser st = Standardiser::fit(train);
    const LogisticModel m = fit_logistic_l2(st.apply(train), train_y, lambda);
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (fold[i] == f) score[i] = m.score(st.apply(rows[i]));
  }
  return score;
}

// Percentile bootstrap of the AUC over samples, resampled within each group.
std::pair<double, double> bootstrap_interval(const std::vector<double>& a,
                                             const std::vector<double>& b, int resamples,
                                             std::mt19937_64& rng) {
  if (resamples <= 0) return {std::nan(""), std::nan("")};
  std::vector<double> aucs, ra(a.size()), rb(b.size());
  for (int r = 0; r < resamples; ++r) {
    for (double& v : ra) v = a[below(rng, a.size())];
    for (double& v : rb) v = b[below(rng, b.size())];
    aucs.push_back(mann_whitney_auc(ra, rb));
  }
  std::sort(aucs.begin(), aucs.end());
  auto at = [&](double q) {
    const double pos = q * static_cast<double>(aucs.size() - 1);
    const auto lo = static_cast<std::size_t>(pos);
    const std::size_t hi = std::min(lo + 1, aucs.size() - 1);
    return aucs[lo] + (aucs[hi] - aucs[lo]) * (pos - static_cast<double>(lo));
  };
  return {at(0.025), at(0.975)};
}

}  // namespace

double LogisticModel::score(const std::vector<double>& x) const {
  double eta = intercept;
  for (std::size_t j = 0; j < coefficients.size(); ++j) eta += coefficients[j] * x[j];
  return eta;
}

LogisticModel fit_logistic_l2(const FeatureRows& rows, const std::vector<int>& y, double lambda) {
  if (rows.empty() || rows.size() != y.size())
    throw Error("logistic regression: " + std::to_string(rows.size()) + " rows and " +
                std::to_string(y.size()) + " labels");
  if (!(lambda > 0)) throw Error("logistic regression: lambda must be > 0");
  const auto n = static_cast<Eigen::Index>(rows.size());
  const auto p = static_cast<Eigen::Index>(rows[0].size());
  Eigen::MatrixXd x(n, p + 1);
  Eigen::VectorXd t(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto& r = rows[static_cast<std::size_t>(i)];
    if (static_cast<Eigen::Index>(r.size()) != p)
      throw Error("logistic regression: row " + std::to_string(i) + " has " +
                  std::to_string(r.size()) + " features, not " + std::to_string(p));
    const int label = y[static_cast<std::size_t>(i)];
    if (label != 0 && label != 1) throw Error("logistic regression: labels must be 0 or 1");
    x(i, 0) = 1;
    for (Eigen::Index j = 0; j < p; ++j) x(i, j + 1) = r[static_cast<std::size_t>(j)];
    t(i) = label;
  }
  Eigen::VectorXd penalty = Eigen::VectorXd::Constant(p + 1, lambda);
  penalty(0) = 0;
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(p + 1);
  double f = objective(x, t, beta, lambda);
  LogisticModel m;
  for (m.iterations = 1; m.iterations <= 100; ++m.iterations) {
    const Eigen::VectorXd eta = x * beta;
    Eigen::VectorXd mu(n), w(n);
    for (Eigen::Index i = 0; i < n; ++i) mu(i) = sigmoid(eta(i)), w(i) = mu(i) * (1 - mu(i));
    const Eigen::VectorXd grad = x.transpose() * (mu - t) + penalty.cwiseProduct(beta);
    Eigen::MatrixXd hess = x.transpose() * w.asDiagonal() * x;
    hess.diagonal() += penalty;
    Eigen::VectorXd step = hess.ldlt().solve(grad);
    // Newton with step halving: the objective is convex, so a shorter step always helps.
    double scale = 1, next = objective(x, t, beta - step, lambda);
    while (next > f && scale > 1e-10) {
      scale /= 2;
      next = objective(x, t, beta - scale * step, lambda);
    }
    beta -= scale * step;
    const double change = f - next;
    f = next;
    if ((scale * step).cwiseAbs().maxCoeff() < 1e-10 || change < 1e-14 * (1 + std::abs(f))) break;
  }
  if (m.iterations > 100) throw Error("logistic regression: Newton's method did not converge");
  m.intercept = beta(0);
  m.coefficients.assign(beta.data() + 1, beta.data() + beta.size());
  return m;
}

Standardiser Standardiser::fit(const FeatureRows& x) {
  Standardiser s;
  const std::size_t p = x.empty() ? 0 : x[0].size();
  s.mean.assign(p, 0), s.scale.assign(p, 0);
  for (const auto& r : x)
    for (std::size_t j = 0; j < p; ++j) s.mean[j] += r[j];
  for (double& m : s.mean) m /= static_cast<double>(x.size());
  for (const auto& r : x)
    for (std::size_t j = 0; j < p; ++j) s.scale[j] += (r[j] - s.mean[j]) * (r[j] - s.mean[j]);
  for (double& v : s.scale) {
    v = std::sqrt(v / static_cast<double>(x.size()));
    if (!(v > 1e-300)) v = 1;
  }
  return s;
}

std::vector<double> Standardiser::apply(const std::vector<double>& row) const {
  std::vector<double> out(row.size());
  for (std::size_t j = 0; j < row.size(); ++j) out[j] = (row[j] - mean[j]) / scale[j];
  return out;
}

FeatureRows Standardiser::apply(const FeatureRows& rows) const {
  FeatureRows out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(apply(r));
  return out;
}

double mann_whitney_auc(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) return std::nan("");
  // Rank sum of A in the pooled sample, ties given their mean rank.
  std::vector<std::pair<double, int>> all;
  for (double v : a) all.emplace_back(v, 1);
  for (double v : b) all.emplace_back(v, 0);
  std::sort(all.begin(), all.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  double rank_sum = 0;
  for (std::size_t i = 0; i < all.size();) {
    std::size_t j = i;
    while (j < all.size() && all[j].first == all[i].first) ++j;
    const double rank = 0.5 * static_cast<double>(i + 1 + j);  // mean of ranks i+1 .. j
    for (std::size_t k = i; k < j; ++k)
      if (all[k].second) rank_sum += rank;
    i = j;
  }
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  return (rank_sum - na * (na + 1) / 2) / (na * nb);
}

TwoSampleResult classifier_two_sample_test(const FeatureRows& a, const FeatureRows& b,
                                           const TwoSampleOptions& o) {
  if (a.size() < 2 || b.size() < 2)
    throw Error("two-sample test: each group needs at least 2 samples, not " +
                std::to_string(a.size()) + " and " + std::to_string(b.size()));
  if (o.folds < 2 || o.repeats < 1 || o.bootstrap < 0)
    throw Error("two-sample test: needs folds >= 2, repeats >= 1 and bootstrap >= 0");
  FeatureRows rows(a.begin(), a.end());
  rows.insert(rows.end(), b.begin(), b.end());
  std::vector<int> y(rows.size(), 0);
  std::fill(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(a.size()), 1);
  for (const auto& r : rows)
    if (r.size() != rows[0].size()) throw Error("two-sample test: rows differ in length");

  TwoSampleResult res;
  res.n_a = static_cast<int>(a.size()), res.n_b = static_cast<int>(b.size());
  res.folds = std::min({o.folds, res.n_a, res.n_b});
  res.repeats = o.repeats, res.lambda = o.lambda;
  std::mt19937_64 rng(o.seed);
  std::vector<double> mean_score(rows.size(), 0);
  for (int r = 0; r < o.repeats; ++r) {
    const std::vector<double> s = out_of_fold_scores(rows, y, res.folds, o.lambda, rng);
    for (std::size_t i = 0; i < s.size(); ++i) mean_score[i] += s[i] / o.repeats;
    res.repeat_aucs.push_back(
        mann_whitney_auc({s.begin(), s.begin() + static_cast<std::ptrdiff_t>(a.size())},
                         {s.begin() + static_cast<std::ptrdiff_t>(a.size()), s.end()}));
  }
  res.auc = std::accumulate(res.repeat_aucs.begin(), res.repeat_aucs.end(), 0.0) / o.repeats;
  res.auc_min = *std::min_element(res.repeat_aucs.begin(), res.repeat_aucs.end());
  res.auc_max = *std::max_element(res.repeat_aucs.begin(), res.repeat_aucs.end());
  const auto split = mean_score.begin() + static_cast<std::ptrdiff_t>(a.size());
  std::tie(res.ci_low, res.ci_high) =
      bootstrap_interval({mean_score.begin(), split}, {split, mean_score.end()}, o.bootstrap, rng);

  for (std::size_t c = 0; c < rows[0].size(); ++c) res.features.push_back(separation(a, b, c));
  res.ranking.resize(res.features.size());
  std::iota(res.ranking.begin(), res.ranking.end(), std::size_t{0});
  std::stable_sort(res.ranking.begin(), res.ranking.end(), [&](std::size_t l, std::size_t r) {
    const auto &fl = res.features[l], &fr = res.features[r];
    if (fl.folded != fr.folded) return fl.folded > fr.folded;
    return std::abs(fl.effect) > std::abs(fr.effect);
  });
  const Standardiser st = Standardiser::fit(rows);
  res.model = fit_logistic_l2(st.apply(rows), y, o.lambda);
  return res;
}

}  // namespace natlab::analysis
