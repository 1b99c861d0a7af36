#include "analysis/embedding.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <string>

#include "core/error.hpp"

namespace natlab::analysis {
namespace {

void check_shape(const std::vector<double>& x, int n, int d, const char* what) {
  if (n < 0 || d < 1 || x.size() != static_cast<std::size_t>(n) * static_cast<std::size_t>(d))
    throw Error(std::string(what) + ": " + std::to_string(x.size()) + " values are not " +
                std::to_string(n) + " points of " + std::to_string(d));
  for (double v : x)
    if (!std::isfinite(v)) throw Error(std::string(what) + ": a coordinate is not finite");
}

// Squared Euclidean distances between all rows of x (n × d), n × n.
std::vector<double> squared_distances(const std::vector<double>& x, int n, int d) {
  std::vector<double> out(static_cast<std::size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double s = 0;
      for (int c = 0; c < d; ++c) {
        const double t =
            x[static_cast<std::size_t>(i) * d + c] - x[static_cast<std::size_t>(j) * d + c];
        s += t * t;
      }
      out[static_cast<std::size_t>(i) * n + j] = out[static_cast<std::size_t>(j) * n + i] = s;
    }
  return out;
}

// Row i of the conditional affinities p(j|i) ∝ exp(−β dᵢⱼ²), β found by bisection so that the
// row's entropy is log(perplexity) (natural logarithm, as sklearn). `row` gets the n values.
void calibrate_row(const double* dist, int n, int i, double perplexity, float* row) {
  const double target = std::log(perplexity);
  double beta = 1, lo = 0, hi = std::numeric_limits<double>::infinity();
  double dmin = std::numeric_limits<double>::infinity();
  for (int j = 0; j < n; ++j)
    if (j != i) dmin = std::min(dmin, dist[j]);
  std::vector<double> p(static_cast<std::size_t>(n), 0.0);
  for (int step = 0; step < 200; ++step) {
    double sum = 0, weighted = 0;
    for (int j = 0; j < n; ++j) {
      // Shifted by the nearest distance: exp never underflows to all zeros; the shift cancels.
      p[j] = j == i ? 0.0 : std::exp(-beta * (dist[j] - dmin));
      sum += p[j];
      weighted += p[j] * (dist[j] - dmin);
    }
    const double entropy = std::log(sum) + beta * weighted / sum;
    for (int j = 0; j < n; ++j) p[j] /= sum;
    if (std::abs(entropy - target) < 1e-5) break;
    if (entropy > target) {  // too flat: sharpen
      lo = beta;
      beta = std::isinf(hi) ? beta * 2 : (beta + hi) / 2;
    } else {
      hi = beta;
      beta = (beta + lo) / 2;
    }
  }
  for (int j = 0; j < n; ++j) row[j] = static_cast<float>(p[j]);
}

// The symmetrised joint affinities pᵢⱼ = (p(j|i) + p(i|j)) / 2n, at least 10⁻¹², n × n.
std::vector<float> joint_affinities(const std::vector<double>& x, int n, int d, double perplexity) {
  const std::vector<double> dist = squared_distances(x, n, d);
  std::vector<float> p(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i)
    calibrate_row(dist.data() + static_cast<std::size_t>(i) * n, n, i, perplexity,
                  p.data() + static_cast<std::size_t>(i) * n);
  const double scale = 1.0 / (2.0 * n);
  for (int i = 0; i < n; ++i)
    for (int j = i; j < n; ++j) {
      float& a = p[static_cast<std::size_t>(i) * n + j];
      float& b = p[static_cast<std::size_t>(j) * n + i];
      const float v = i == j ? 0.0f : std::max(static_cast<float>((a + b) * scale), 1e-12f);
      a = b = v;
    }
  return p;
}

// The KL gradient of the map y (n × 2) against the affinities p times `exaggeration`:
// ∂C/∂yᵢ = 4 Σⱼ (e pᵢⱼ − qᵢⱼ)(yᵢ − yⱼ)(1 + |yᵢ − yⱼ|²)⁻¹.
void gradient(const std::vector<float>& p, const std::vector<double>& y, int n, double exaggeration,
              double* grad) {
  double z = 0;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const double dx = y[2 * i] - y[2 * j], dy = y[2 * i + 1] - y[2 * j + 1];
      z += 2.0 / (1.0 + dx * dx + dy * dy);
    }
  const double inv_z = 1.0 / std::max(z, std::numeric_limits<double>::min());
  for (int i = 0; i < n; ++i) {
    const float* prow = p.data() + static_cast<std::size_t>(i) * n;
    double gx = 0, gy = 0;
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const double dx = y[2 * i] - y[2 * j], dy = y[2 * i + 1] - y[2 * j + 1];
      const double num = 1.0 / (1.0 + dx * dx + dy * dy);
      const double m = (exaggeration * prow[j] - num * inv_z) * num;
      gx += m * dx;
      gy += m * dy;
    }
    grad[2 * i] = 4 * gx;
    grad[2 * i + 1] = 4 * gy;
  }
}

// Standard normal values from a 64-bit Mersenne Twister by Box–Muller, so that a seed gives the
// same map with any standard library.
std::vector<double> normal_values(std::size_t count, std::uint64_t seed) {
  std::mt19937_64 gen(seed);
  std::vector<double> out(count);
  const double to_unit = 1.0 / 18446744073709551616.0;  // 2⁻⁶⁴
  for (std::size_t i = 0; i < count; i += 2) {
    const double u1 = (static_cast<double>(gen()) + 0.5) * to_unit;
    const double u2 = (static_cast<double>(gen()) + 0.5) * to_unit;
    const double r = std::sqrt(-2.0 * std::log(u1));
    out[i] = r * std::cos(2 * M_PI * u2);
    if (i + 1 < count) out[i + 1] = r * std::sin(2 * M_PI * u2);
  }
  return out;
}

}  // namespace

Pca fit_pca(const std::vector<double>& x, int n, int d, int k) {
  check_shape(x, n, d, "PCA");
  if (n < 2) throw Error("PCA needs at least 2 points, not " + std::to_string(n));
  if (k < 1 || k > d)
    throw Error("PCA: " + std::to_string(k) + " components of " + std::to_string(d) +
                " dimensions");
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> m(
      x.data(), n, d);
  const Eigen::RowVectorXd mean = m.colwise().mean();
  const Eigen::MatrixXd centred = m.rowwise() - mean;
  const Eigen::MatrixXd cov = centred.transpose() * centred / static_cast<double>(n - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw Error("PCA: the eigen decomposition did not converge");
  Pca pca;
  pca.dims = d;
  pca.mean.assign(mean.data(), mean.data() + d);
  pca.total_variance = cov.trace();
  for (int c = 0; c < k; ++c) {
    const int col = d - 1 - c;  // eigenvalues come in increasing order
    Eigen::VectorXd v = eig.eigenvectors().col(col);
    Eigen::Index largest = 0;
    v.cwiseAbs().maxCoeff(&largest);
    if (v(largest) < 0) v = -v;
    pca.components.insert(pca.components.end(), v.data(), v.data() + d);
    pca.variance.push_back(std::max(0.0, eig.eigenvalues()(col)));
  }
  return pca;
}

std::vector<double> pca_project(const Pca& pca, const std::vector<double>& x, int n) {
  check_shape(x, n, pca.dims, "PCA projection");
  const int d = pca.dims, k = pca.count();
  std::vector<double> out(static_cast<std::size_t>(n) * k, 0.0);
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < k; ++c) {
      double s = 0;
      for (int j = 0; j < d; ++j)
        s += (x[static_cast<std::size_t>(i) * d + j] - pca.mean[j]) *
             pca.components[static_cast<std::size_t>(c) * d + j];
      out[static_cast<std::size_t>(i) * k + c] = s;
    }
  return out;
}

void TsneOptions::validate(int n) const {
  if (n < 2 || n > max_tsne_points)
    throw Error("t-SNE maps 2 to " + std::to_string(max_tsne_points) + " points, not " +
                std::to_string(n));
  if (!(perplexity > 0) || !(perplexity < n - 1))
    throw Error("t-SNE perplexity must be above 0 and below the number of points − 1 (" +
                std::to_string(n - 1) + "), not " + std::to_string(perplexity));
  if (iterations < 1) throw Error("t-SNE needs at least 1 iteration");
  if (!(learning_rate > 0) || !std::isfinite(learning_rate))
    throw Error("t-SNE learning rate must be positive");
  if (!(early_exaggeration >= 1) || !std::isfinite(early_exaggeration))
    throw Error("t-SNE early exaggeration must be at least 1");
  if (exaggeration_iterations < 0 || momentum_switch < 0)
    throw Error("t-SNE iteration counts must not be negative");
}

std::vector<double> tsne(const std::vector<double>& x, int n, int d, const TsneOptions& o) {
  o.validate(n);
  check_shape(x, n, d, "t-SNE");
  const std::vector<float> p = joint_affinities(x, n, d, o.perplexity);
  std::vector<double> y = normal_values(static_cast<std::size_t>(n) * 2, o.seed);
  for (double& v : y) v *= 1e-4;
  const std::size_t size = y.size();
  // Gradient, last step and gains of each coordinate, in one buffer.
  std::vector<double> state(3 * size, 0.0);
  double* const grad = state.data();
  double* const update = grad + size;
  double* const gains = update + size;
  std::fill(gains, gains + size, 1.0);
  for (int it = 0; it < o.iterations; ++it) {
    const double exaggeration = it < o.exaggeration_iterations ? o.early_exaggeration : 1.0;
    const double momentum = it < o.momentum_switch ? 0.5 : 0.8;
    gradient(p, y, n, exaggeration, grad);
    for (std::size_t c = 0; c < size; ++c) {
      // Gains grow where the step keeps its direction against the gradient and shrink where
      // it flips, so each coordinate finds its own step size.
      gains[c] = update[c] * grad[c] < 0 ? gains[c] + 0.2 : gains[c] * 0.8;
      gains[c] = std::max(gains[c], 0.01);
      update[c] = momentum * update[c] - o.learning_rate * gains[c] * grad[c];
      y[c] += update[c];
    }
    double mx = 0, my = 0;  // the cost does not see translation: keep the map centred
    for (int i = 0; i < n; ++i) mx += y[2 * i], my += y[2 * i + 1];
    mx /= n, my /= n;
    for (int i = 0; i < n; ++i) y[2 * i] -= mx, y[2 * i + 1] -= my;
  }
  return y;
}

double trustworthiness(const std::vector<double>& x, int dx, const std::vector<double>& y, int dy,
                       int n, int k) {
  check_shape(x, n, dx, "trustworthiness, input");
  check_shape(y, n, dy, "trustworthiness, map");
  if (k < 1 || !(k < n / 2.0))
    throw Error("trustworthiness needs 1 ≤ k < n / 2, not k = " + std::to_string(k) +
                " for n = " + std::to_string(n));
  const std::vector<double> din = squared_distances(x, n, dx), dmap = squared_distances(y, n, dy);
  std::vector<int> order, rank(static_cast<std::size_t>(n));
  auto others = [&](int i) {  // 0 … n − 1 without i
    order.resize(static_cast<std::size_t>(n));
    std::iota(order.begin(), order.end(), 0);
    order.erase(order.begin() + i);
  };
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    const double* a = din.data() + static_cast<std::size_t>(i) * n;
    const double* b = dmap.data() + static_cast<std::size_t>(i) * n;
    others(i);
    std::stable_sort(order.begin(), order.end(), [&](int u, int v) { return a[u] < a[v]; });
    for (int r = 0; r < n - 1; ++r) rank[order[r]] = r + 1;
    others(i);
    std::partial_sort(order.begin(), order.begin() + k, order.end(),
                      [&](int u, int v) { return b[u] < b[v] || (b[u] == b[v] && u < v); });
    for (int r = 0; r < k; ++r) sum += std::max(0, rank[order[r]] - k);
  }
  return 1.0 - sum * 2.0 / (static_cast<double>(n) * k * (2.0 * n - 3.0 * k - 1.0));
}

}  // namespace natlab::analysis
