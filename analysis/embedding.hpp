#pragma once
// Two-dimensional maps of high-dimensional points, for the model's latent figure: principal
// component analysis, t-SNE (van der Maaten & Hinton 2008, exact gradient), and the
// trustworthiness of a map (Venna & Kaski 2001, as sklearn.manifold.trustworthiness computes
// it), which says how well a map keeps each point's nearest neighbours.
// Points are row-major: n rows of d values.
#include <cstdint>
#include <vector>

namespace natlab::analysis {

struct Pca {
  int dims = 0;                    // d of the input
  std::vector<double> mean;        // d
  std::vector<double> components;  // k × d, unit rows, by decreasing variance
  std::vector<double> variance;    // k: the variance along each component
  double total_variance = 0;       // the sum over all d directions
  int count() const { return static_cast<int>(variance.size()); }
};

// The first k principal components of the covariance of x (n × d). Each component's sign makes
// its largest-magnitude entry positive, so the same data give the same axes. Needs n ≥ 2 and
// 1 ≤ k ≤ d; throws natlab::Error otherwise.
Pca fit_pca(const std::vector<double>& x, int n, int d, int k);
// x (n × pca.dims) in the components' coordinates: n × k.
std::vector<double> pca_project(const Pca& pca, const std::vector<double>& x, int n);

inline constexpr int max_tsne_points = 5000;  // the exact gradient costs n² per iteration

struct TsneOptions {
  double perplexity = 30;  // effective number of neighbours; must be below n − 1
  int iterations = 1000;
  double learning_rate = 200;
  double early_exaggeration = 12;  // P is multiplied by it for the first exaggeration_iterations
  int exaggeration_iterations = 250;
  int momentum_switch = 250;   // momentum 0.5 before this iteration, 0.8 from it on
  std::uint64_t seed = 1;      // of the initial map: normal, standard deviation 10⁻⁴
  void validate(int n) const;  // throws natlab::Error naming the option
};

// The t-SNE map of x (n × d, 2 ≤ n ≤ max_tsne_points) in two dimensions: n × 2. Gaussian
// input affinities calibrated per point by binary search to the perplexity, symmetrised;
// Student-t map affinities; gradient descent with momentum and per-coordinate gains (Jacobs
// 1988) as in the 2008 paper. Same input and options, same map.
std::vector<double> tsne(const std::vector<double>& x, int n, int d,
                         const TsneOptions& options = {});

// Trustworthiness T(k) of the map y (n × dy) of x (n × dx), Euclidean distances:
// 1 − 2 / (n k (2n − 3k − 1)) Σᵢ Σ_{j ∈ Uᵢ} (r(i, j) − k), Uᵢ the k nearest neighbours of i in
// the map that are not among its k nearest in the input, r(i, j) the rank of j by distance from
// i in the input (1: nearest). 1 when the map keeps every neighbourhood. Needs k < n / 2.
double trustworthiness(const std::vector<double>& x, int dx, const std::vector<double>& y, int dy,
                       int n, int k = 5);

}  // namespace natlab::analysis
