#pragma once
// The mixture prior: ex-post density estimation (Ghosh et al. 2020, "From variational to
// deterministic autoencoders"). A VAE's aggregate posterior does not fill N(0, I), so samples from
// the prior land where no training clip encodes; a Gaussian mixture fitted to the training clips'
// posterior means draws where the encoder really puts motion. One mixture per content class (EM,
// k-means++ start, the number of components chosen by BIC), so samples can be drawn from chosen
// classes; drawing the class by its share of the training clips gives the whole data's mixture.
//
// Plain C++ (no torch): the model stores it in its file (generator/model_file.cpp, meta key
// "latent_prior") and the tests fit it on synthetic data.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace natlab {

inline constexpr const char* kLatentPriorFormat = "natlab-latent-prior";
inline constexpr int kLatentPriorVersion = 1;

// BIC is no guide for a component of a handful of points in many dimensions: K ≤ n / this.
inline constexpr int kMinPointsPerComponent = 10;

struct MixtureOptions {
  std::string covariance = "full";  // "full" or "diag"
  int max_components = 8;           // BIC chooses among 1..max_components (≤ n / 10)
  int restarts = 3;                 // k-means++ starts per K; the highest likelihood is kept
  int max_iterations = 300;
  double tolerance = 1e-7;  // stop when the mean log-likelihood per point gains less than this
  // Pseudo-observations of `reference_variance` added to every component's covariance (a MAP
  // estimate): keeps a component of few points from collapsing onto them, which would replay
  // training clips. Negligible for components of many points.
  double shrinkage = 1.0;
  std::vector<double> reference_variance;  // per dimension; empty: the fitted data's own
  std::uint64_t seed = 1;
  void validate() const;  // throws natlab::FieldError naming the option
};

struct GaussianMixture {
  int dims = 0;
  bool full = false;
  std::vector<double> weights;  // K, summing to 1
  std::vector<double> means;    // K × dims
  // diag: K × dims standard deviations; full: K × dims × dims lower Cholesky factors (row-major)
  std::vector<double> factors;
  double log_likelihood = 0;  // of the data it was fitted on (sum over points)
  double bic = 0;

  int components() const { return static_cast<int>(weights.size()); }
  long parameters() const;  // free parameters, for BIC
  double log_density(const double* x) const;
  // Sum of log densities of n points (n × dims).
  double total_log_likelihood(const std::vector<double>& x, int n) const;
  // One draw: component by weight, then mean + factor·ε; `normals` gives N(0, 1) values.
  template <class Normals>
  void draw(double u, Normals&& normals, double* out) const;

  nlohmann::json to_json() const;
  static GaussianMixture from_json(const nlohmann::json& j, int dims, const std::string& context);
};

// EM with k components on n points (n × dims, row-major).
GaussianMixture fit_mixture(const std::vector<double>& x, int n, int dims, int k,
                            const MixtureOptions& options);

// The mixture of 1..max_components components with the lowest BIC = −2·log L + p·ln n; `bic` gets
// the BIC of every K tried (index K−1).
GaussianMixture select_mixture(const std::vector<double>& x, int n, int dims,
                               const MixtureOptions& options, std::vector<double>* bic = nullptr);

struct LatentPrior {
  int dims = 0;
  std::string covariance = "full";
  std::string dataset_fingerprint;        // the training data it was fitted to
  std::vector<std::string> classes;       // the dataset's label names; index = label
  std::vector<int> clips;                 // training clips per class
  std::vector<GaussianMixture> mixtures;  // per class (no components for a class without clips)

  int class_index(const std::string& name) const;  // -1 when absent
  // Throws natlab::Error naming the class and the known ones.
  int require_class(const std::string& name) const;
  // The class of each of n samples, drawn by its share of the training clips among `allowed`
  // (names; empty: every class). Same seed, same classes.
  std::vector<int> draw_classes(int n, const std::vector<std::string>& allowed,
                                std::uint64_t seed) const;
  // log p(z): the classes' mixtures weighted by their shares of the training clips.
  double log_density(const double* z) const;
  // One latent per entry of `classes` (n × dims); same seed, same bits.
  std::vector<float> draw(const std::vector<int>& classes, std::uint64_t seed) const;

  nlohmann::json to_json() const;
  nlohmann::json summary() const;  // covariance, components per class, clips
  static LatentPrior from_json(const nlohmann::json& j, int dims, const std::string& context);
};

// One mixture per class of the n latent means (n × dims) with these labels (indices into
// label_names); negative labels are left out.
LatentPrior fit_latent_prior(const std::vector<float>& mu, int n, int dims,
                             const std::vector<int>& labels,
                             const std::vector<std::string>& label_names,
                             const MixtureOptions& options);

// n class names in the proportions of `reference` (largest remainder; ties to the class met
// first), in the order classes first appear there: Gen gets the class mix of the Orig set.
std::vector<std::string> matching_class_mix(const std::vector<std::string>& reference, int n);

// ---------------------------------------------------------------- template definition

template <class Normals>
void GaussianMixture::draw(double u, Normals&& normals, double* out) const {
  int k = 0;
  for (double acc = weights[0]; k + 1 < components() && u >= acc; acc += weights[++k]) {}
  const double* m = &means[static_cast<std::size_t>(k) * dims];
  std::vector<double> eps(static_cast<std::size_t>(dims));
  for (double& e : eps) e = normals();
  if (!full) {
    const double* s = &factors[static_cast<std::size_t>(k) * dims];
    for (int d = 0; d < dims; ++d) out[d] = m[d] + s[d] * eps[static_cast<std::size_t>(d)];
    return;
  }
  const double* l = &factors[static_cast<std::size_t>(k) * dims * dims];
  for (int a = 0; a < dims; ++a) {
    double v = m[a];
    for (int b = 0; b <= a; ++b)
      v += l[static_cast<std::size_t>(a) * dims + b] * eps[static_cast<std::size_t>(b)];
    out[a] = v;
  }
}

}  // namespace natlab
