// PCA, t-SNE and trustworthiness (analysis/embedding.hpp) against known components and against
// scikit-learn's numbers on the same data (tests/data/analysis/tsne/, made by make_reference.py
// there; reference.json holds the command and the versions).
#include "analysis/embedding.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace natlab::analysis {
namespace {

const std::string kDir = std::string(NATLAB_TEST_DATA) + "/analysis/tsne/";

// A CSV of numbers; with `first_is_label` the first column goes to `labels`.
std::vector<double> read_csv(const std::string& path, int& columns, std::vector<int>* labels) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::string line;
  std::vector<double> out;
  columns = 0;
  while (std::getline(in, line)) {
    if (line.empty() || std::isalpha(static_cast<unsigned char>(line[0]))) continue;
    std::stringstream ss(line);
    std::string cell;
    int c = 0;
    while (std::getline(ss, cell, ',')) {
      if (labels && c == 0)
        labels->push_back(std::stoi(cell));
      else
        out.push_back(std::stod(cell));
      ++c;
    }
    columns = labels ? c - 1 : c;
  }
  return out;
}

struct Blobs {
  std::vector<double> x;
  std::vector<int> labels;
  int d = 0, n = 0;
  nlohmann::json reference;
};

const Blobs& blobs() {
  static const Blobs b = [] {
    Blobs b;
    b.x = read_csv(kDir + "blobs.csv", b.d, &b.labels);
    b.n = static_cast<int>(b.labels.size());
    std::ifstream in(kDir + "reference.json");
    b.reference = nlohmann::json::parse(in);
    return b;
  }();
  return b;
}

TEST(Pca, FindsTheKnownComponentsAndVariances) {
  // 12 points on an ellipse in 4-D: 3·a along u1, 1·b along u2 (a, b uncorrelated, mean 0,
  // variance 1 each), offset from the origin.
  const double s = 1 / std::sqrt(2.0);
  const std::vector<double> u1{s, s, 0, 0}, u2{0, 0, -0.6, 0.8}, offset{1, -2, 3, 5};
  const int n = 12, d = 4;
  std::vector<double> x, a, b;
  for (int k = 0; k < n; ++k) {
    a.push_back(std::sqrt(2.0) * std::cos(2 * M_PI * k / n));
    b.push_back(std::sqrt(2.0) * std::sin(2 * M_PI * k / n));
    for (int j = 0; j < d; ++j) x.push_back(offset[j] + 3 * a.back() * u1[j] + b.back() * u2[j]);
  }
  const Pca pca = fit_pca(x, n, d, 2);
  ASSERT_EQ(pca.count(), 2);
  const double bessel = n / (n - 1.0);
  EXPECT_NEAR(pca.variance[0], 9 * bessel, 1e-9);
  EXPECT_NEAR(pca.variance[1], 1 * bessel, 1e-9);
  EXPECT_NEAR(pca.total_variance, 10 * bessel, 1e-9);
  for (int j = 0; j < d; ++j) {
    EXPECT_NEAR(pca.mean[j], offset[j], 1e-12);
    // Signs: the largest-magnitude entry is positive (u1 ties: its first entry; u2: +0.8).
    EXPECT_NEAR(pca.components[j], u1[j], 1e-9) << j;
    EXPECT_NEAR(pca.components[d + j], u2[j], 1e-9) << j;
  }
  const std::vector<double> scores = pca_project(pca, x, n);
  for (int k = 0; k < n; ++k) {
    EXPECT_NEAR(scores[2 * k], 3 * a[k], 1e-9);
    EXPECT_NEAR(scores[2 * k + 1], b[k], 1e-9);
  }
  EXPECT_THROW(fit_pca(x, n, d, 5), Error);
  EXPECT_THROW(fit_pca(x, n, 5, 2), Error);
}

TEST(Trustworthiness, MatchesSklearnOnTheSameMap) {
  const Blobs& b = blobs();
  ASSERT_EQ(b.n, 300);
  ASSERT_EQ(b.d, 10);
  int dy = 0;
  const std::vector<double> map = read_csv(kDir + "sklearn_map.csv", dy, nullptr);
  ASSERT_EQ(dy, 2);
  EXPECT_NEAR(trustworthiness(b.x, b.d, map, 2, b.n, 5),
              b.reference["sklearn_map_trustworthiness"].get<double>(), 1e-12);
  // The same for natlab's PCA (signs do not change neighbourhoods).
  const std::vector<double> pca = pca_project(fit_pca(b.x, b.n, b.d, 2), b.x, b.n);
  EXPECT_NEAR(trustworthiness(b.x, b.d, pca, 2, b.n, 5),
              b.reference["pca_trustworthiness"].get<double>(), 1e-12);
  // A map that is the input itself keeps every neighbourhood.
  EXPECT_DOUBLE_EQ(trustworthiness(b.x, b.d, b.x, b.d, b.n, 5), 1.0);
  EXPECT_THROW(trustworthiness(b.x, b.d, map, 2, b.n, 150), Error);
}

TEST(Tsne, SeparatesWellSeparatedClusters) {
  const Blobs& b = blobs();
  const std::vector<double> y = tsne(b.x, b.n, b.d);
  ASSERT_EQ(y.size(), static_cast<std::size_t>(2 * b.n));
  // Every point's nearest map neighbour is of its own cluster, and each cluster's points lie
  // closer to their own centroid than to any other.
  std::vector<double> cx(4, 0), cy(4, 0), count(4, 0);
  for (int i = 0; i < b.n; ++i)
    cx[b.labels[i]] += y[2 * i], cy[b.labels[i]] += y[2 * i + 1], ++count[b.labels[i]];
  for (int c = 0; c < 4; ++c) cx[c] /= count[c], cy[c] /= count[c];
  int misplaced = 0, wrong_neighbour = 0;
  for (int i = 0; i < b.n; ++i) {
    int nearest = -1, best = -1;
    double dn = INFINITY, dc = INFINITY;
    for (int j = 0; j < b.n; ++j) {
      const double d2 = std::pow(y[2 * i] - y[2 * j], 2) + std::pow(y[2 * i + 1] - y[2 * j + 1], 2);
      if (j != i && d2 < dn) dn = d2, nearest = j;
    }
    for (int c = 0; c < 4; ++c) {
      const double d2 = std::pow(y[2 * i] - cx[c], 2) + std::pow(y[2 * i + 1] - cy[c], 2);
      if (d2 < dc) dc = d2, best = c;
    }
    wrong_neighbour += b.labels[nearest] != b.labels[i];
    misplaced += best != b.labels[i];
  }
  EXPECT_EQ(wrong_neighbour, 0);
  EXPECT_EQ(misplaced, 0);
  // Same seed, same map; another seed, another map.
  EXPECT_EQ(tsne(b.x, b.n, b.d), y);
  TsneOptions other;
  other.seed = 2;
  EXPECT_NE(tsne(b.x, b.n, b.d, other), y);
}

// natlab's t-SNE keeps neighbourhoods as well as scikit-learn's exact t-SNE with the same options
// (reference.json: the mean over 5 seeds; their spread is 0.003): within 0.01, and clearly better
// than PCA (0.92 there).
TEST(Tsne, TrustworthinessMatchesSklearn) {
  const Blobs& b = blobs();
  const double ref = b.reference["tsne_trustworthiness_mean"].get<double>();
  const double pca = b.reference["pca_trustworthiness"].get<double>();
  ASSERT_GT(ref, pca + 0.03);  // the data set tells a good map from a poor one
  for (std::uint64_t seed : {1, 7}) {
    TsneOptions o;
    o.seed = seed;
    const double t = trustworthiness(b.x, b.d, tsne(b.x, b.n, b.d, o), 2, b.n, 5);
    EXPECT_NEAR(t, ref, 0.01) << "seed " << seed;
    std::cout << "natlab t-SNE, seed " << seed << ": trustworthiness " << t << " (sklearn " << ref
              << ")\n";
  }
}

TEST(Tsne, RejectsImpossibleOptions) {
  const Blobs& b = blobs();
  TsneOptions o;
  o.perplexity = 400;
  EXPECT_THROW(tsne(b.x, b.n, b.d, o), Error);
  EXPECT_THROW(tsne(std::vector<double>(3), 1, 3), Error);
  std::vector<double> bad = b.x;
  bad[5] = NAN;
  EXPECT_THROW(tsne(bad, b.n, b.d), Error);
}

}  // namespace
}  // namespace natlab::analysis
