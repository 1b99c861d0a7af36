#include "generator/latent_prior.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.hpp"
#include "generator/mixture_detail.hpp"

namespace natlab {

using namespace mixture_detail;

namespace {

// Lower Cholesky factor of a symmetric positive definite matrix (row-major, in place below the
// diagonal); a pivot that is not positive gets a tiny floor (the shrinkage keeps that rare).
void cholesky(std::vector<double>& a, int d) {
  for (int i = 0; i < d; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = a[static_cast<std::size_t>(i) * d + j];
      for (int k = 0; k < j; ++k)
        s -= a[static_cast<std::size_t>(i) * d + k] * a[static_cast<std::size_t>(j) * d + k];
      if (i == j)
        a[static_cast<std::size_t>(i) * d + i] = std::sqrt(std::max(s, 1e-12));
      else
        a[static_cast<std::size_t>(i) * d + j] = s / a[static_cast<std::size_t>(j) * d + j];
    }
  for (int i = 0; i < d; ++i)
    for (int j = i + 1; j < d; ++j) a[static_cast<std::size_t>(i) * d + j] = 0;
}

// Log density of component k at x (without the weight).
double component_log_density(const GaussianMixture& g, int k, const double* x) {
  const int d = g.dims;
  const double* m = &g.means[static_cast<std::size_t>(k) * d];
  double q = 0, log_det = 0;
  if (!g.full) {
    const double* s = &g.factors[static_cast<std::size_t>(k) * d];
    for (int i = 0; i < d; ++i) {
      const double z = (x[i] - m[i]) / s[i];
      q += z * z;
      log_det += 2 * std::log(s[i]);
    }
  } else {
    const double* l = &g.factors[static_cast<std::size_t>(k) * d * d];
    std::vector<double> y(static_cast<std::size_t>(d));
    for (int i = 0; i < d; ++i) {  // forward substitution L·y = x − m
      double v = x[i] - m[i];
      for (int j = 0; j < i; ++j)
        v -= l[static_cast<std::size_t>(i) * d + j] * y[static_cast<std::size_t>(j)];
      y[static_cast<std::size_t>(i)] = v / l[static_cast<std::size_t>(i) * d + i];
      q += y[static_cast<std::size_t>(i)] * y[static_cast<std::size_t>(i)];
      log_det += 2 * std::log(l[static_cast<std::size_t>(i) * d + i]);
    }
  }
  return -0.5 * (d * kLog2Pi + log_det + q);
}

// M step: weights, means and (shrunk) covariances from responsibilities r (n × k).
void maximise(GaussianMixture& g, const std::vector<double>& x, int n, const std::vector<double>& r,
              const std::vector<double>& ref, double tau) {
  const int d = g.dims, k = g.components();
  for (int c = 0; c < k; ++c) {
    double nk = 0;
    for (int i = 0; i < n; ++i) nk += r[static_cast<std::size_t>(i) * k + c];
    g.weights[static_cast<std::size_t>(c)] = std::max(nk, 1e-300) / n;
    double* m = &g.means[static_cast<std::size_t>(c) * d];
    if (nk > 1e-10) {
      std::fill(m, m + d, 0.0);
      for (int i = 0; i < n; ++i) {
        const double w = r[static_cast<std::size_t>(i) * k + c] / nk;
        if (w == 0) continue;
        for (int j = 0; j < d; ++j) m[j] += w * x[static_cast<std::size_t>(i) * d + j];
      }
    }
    if (!g.full) {
      double* s = &g.factors[static_cast<std::size_t>(c) * d];
      for (int j = 0; j < d; ++j) {
        double acc = tau * ref[static_cast<std::size_t>(j)];
        for (int i = 0; i < n; ++i) {
          const double e = x[static_cast<std::size_t>(i) * d + j] - m[j];
          acc += r[static_cast<std::size_t>(i) * k + c] * e * e;
        }
        s[j] = std::sqrt(std::max(acc / (nk + tau), 1e-12));
      }
      continue;
    }
    std::vector<double> cov(static_cast<std::size_t>(d) * d, 0.0), e(static_cast<std::size_t>(d));
    for (int i = 0; i < n; ++i) {
      const double w = r[static_cast<std::size_t>(i) * k + c];
      if (w < 1e-12) continue;
      for (int j = 0; j < d; ++j)
        e[static_cast<std::size_t>(j)] = x[static_cast<std::size_t>(i) * d + j] - m[j];
      for (int a = 0; a < d; ++a)
        for (int b = 0; b <= a; ++b)
          cov[static_cast<std::size_t>(a) * d + b] +=
              w * e[static_cast<std::size_t>(a)] * e[static_cast<std::size_t>(b)];
    }
    for (int a = 0; a < d; ++a) {
      cov[static_cast<std::size_t>(a) * d + a] += tau * ref[static_cast<std::size_t>(a)];
      for (int b = 0; b <= a; ++b) cov[static_cast<std::size_t>(a) * d + b] /= nk + tau;
    }
    cholesky(cov, d);
    std::copy(cov.begin(), cov.end(), g.factors.begin() + static_cast<std::ptrdiff_t>(c) * d * d);
  }
}

// E step: responsibilities (n × k); returns the total log-likelihood.
double expect(const GaussianMixture& g, const std::vector<double>& x, int n,
              std::vector<double>& r) {
  const int k = g.components();
  double total = 0;
  std::vector<double> lp(static_cast<std::size_t>(k));
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < k; ++c)
      lp[static_cast<std::size_t>(c)] =
          std::log(g.weights[static_cast<std::size_t>(c)]) +
          component_log_density(g, c, &x[static_cast<std::size_t>(i) * g.dims]);
    const double lse = log_sum_exp(lp);
    total += lse;
    for (int c = 0; c < k; ++c)
      r[static_cast<std::size_t>(i) * k + c] = std::exp(lp[static_cast<std::size_t>(c)] - lse);
  }
  return total;
}

// k-means++ centres, then every point to its nearest centre: the first responsibilities.
std::vector<double> kmeans_pp_start(const std::vector<double>& x, int n, int d, int k,
                                    Random& rng) {
  auto dist2 = [&](int i, int j) {
    double s = 0;
    for (int a = 0; a < d; ++a) {
      const double e =
          x[static_cast<std::size_t>(i) * d + a] - x[static_cast<std::size_t>(j) * d + a];
      s += e * e;
    }
    return s;
  };
  std::vector<int> centres{static_cast<int>(rng.next() % static_cast<std::uint64_t>(n))};
  std::vector<double> nearest(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  while (static_cast<int>(centres.size()) < k) {
    double total = 0;
    for (int i = 0; i < n; ++i) {
      nearest[static_cast<std::size_t>(i)] =
          std::min(nearest[static_cast<std::size_t>(i)], dist2(i, centres.back()));
      total += nearest[static_cast<std::size_t>(i)];
    }
    int pick = 0;
    if (total > 0) {
      double u = rng.uniform() * total;
      for (; pick + 1 < n && u >= nearest[static_cast<std::size_t>(pick)]; ++pick)
        u -= nearest[static_cast<std::size_t>(pick)];
    } else {
      pick = static_cast<int>(rng.next() % static_cast<std::uint64_t>(n));
    }
    centres.push_back(pick);
  }
  std::vector<double> r(static_cast<std::size_t>(n) * k, 0.0);
  for (int i = 0; i < n; ++i) {
    int best = 0;
    for (int c = 1; c < k; ++c)
      if (dist2(i, centres[static_cast<std::size_t>(c)]) <
          dist2(i, centres[static_cast<std::size_t>(best)]))
        best = c;
    r[static_cast<std::size_t>(i) * k + best] = 1.0;
  }
  return r;
}

}  // namespace

void MixtureOptions::validate() const {
  if (covariance != "diag" && covariance != "full")
    throw FieldError("covariance", "must be \"diag\" or \"full\", not \"" + covariance + "\"");
  if (max_components < 1 || max_components > 64)
    throw FieldError("max_components", "must be in 1..64, not " + std::to_string(max_components));
  if (restarts < 1 || restarts > 100) throw FieldError("restarts", "must be in 1..100");
  if (max_iterations < 1) throw FieldError("max_iterations", "must be at least 1");
  if (!(tolerance >= 0)) throw FieldError("tolerance", "must be >= 0");
  if (!(shrinkage >= 0) || !std::isfinite(shrinkage)) throw FieldError("shrinkage", "must be >= 0");
}

long GaussianMixture::parameters() const {
  const long k = components(), d = dims;
  return k * (d + (full ? d * (d + 1) / 2 : d)) + (k - 1);
}

double GaussianMixture::log_density(const double* x) const {
  std::vector<double> lp(static_cast<std::size_t>(components()));
  for (int c = 0; c < components(); ++c)
    lp[static_cast<std::size_t>(c)] =
        std::log(weights[static_cast<std::size_t>(c)]) + component_log_density(*this, c, x);
  return log_sum_exp(lp);
}

double GaussianMixture::total_log_likelihood(const std::vector<double>& x, int n) const {
  double s = 0;
  for (int i = 0; i < n; ++i) s += log_density(&x[static_cast<std::size_t>(i) * dims]);
  return s;
}

GaussianMixture fit_mixture(const std::vector<double>& x, int n, int dims, int k,
                            const MixtureOptions& options) {
  options.validate();
  if (n < 1 || dims < 1 || x.size() != static_cast<std::size_t>(n) * dims)
    throw Error("fit_mixture: " + std::to_string(x.size()) + " values are not " +
                std::to_string(n) + " points of " + std::to_string(dims));
  if (k < 1 || k > n)
    throw Error("fit_mixture: " + std::to_string(k) + " components for " + std::to_string(n) +
                " points");
  std::vector<double> ref =
      options.reference_variance.empty() ? data_variance(x, n, dims) : options.reference_variance;
  if (ref.size() != static_cast<std::size_t>(dims))
    throw Error("fit_mixture: reference variance has the wrong size");
  for (double& v : ref) v = std::max(v, 1e-8);
  GaussianMixture best;
  best.log_likelihood = -std::numeric_limits<double>::infinity();
  for (int start = 0; start < options.restarts; ++start) {
    Random rng(
        mix(mix(options.seed, static_cast<std::uint64_t>(k)), static_cast<std::uint64_t>(start)));
    GaussianMixture g;
    g.dims = dims;
    g.full = options.covariance == "full";
    g.weights.assign(static_cast<std::size_t>(k), 1.0 / k);
    g.means.assign(static_cast<std::size_t>(k) * dims, 0.0);
    g.factors.assign(static_cast<std::size_t>(k) * dims * (g.full ? dims : 1), 0.0);
    std::vector<double> r = kmeans_pp_start(x, n, dims, k, rng);
    double ll = -std::numeric_limits<double>::infinity();
    for (int it = 0; it < options.max_iterations; ++it) {
      maximise(g, x, n, r, ref, options.shrinkage);
      const double next = expect(g, x, n, r);
      const bool done = next - ll < options.tolerance * n;
      ll = next;
      if (done) break;
    }
    if (ll > best.log_likelihood) {
      best = std::move(g);
      best.log_likelihood = ll;
    }
  }
  best.bic = -2 * best.log_likelihood +
             static_cast<double>(best.parameters()) * std::log(static_cast<double>(n));
  return best;
}

GaussianMixture select_mixture(const std::vector<double>& x, int n, int dims,
                               const MixtureOptions& options, std::vector<double>* bic) {
  const int top = std::max(1, std::min(options.max_components, n / kMinPointsPerComponent));
  GaussianMixture best;
  for (int k = 1; k <= top; ++k) {
    GaussianMixture g = fit_mixture(x, n, dims, k, options);
    if (bic) bic->push_back(g.bic);
    if (k == 1 || g.bic < best.bic) best = std::move(g);
  }
  return best;
}

// ---------------------------------------------------------------- files

nlohmann::json GaussianMixture::to_json() const {
  nlohmann::json comps = nlohmann::json::array();
  for (int c = 0; c < components(); ++c) {
    const auto* m = &means[static_cast<std::size_t>(c) * dims];
    nlohmann::json j = {{"weight", weights[static_cast<std::size_t>(c)]},
                        {"mean", std::vector<double>(m, m + dims)}};
    if (!full) {
      const auto* s = &factors[static_cast<std::size_t>(c) * dims];
      j["std"] = std::vector<double>(s, s + dims);
    } else {
      std::vector<double> lower;  // row by row, the diagonal included
      const auto* l = &factors[static_cast<std::size_t>(c) * dims * dims];
      for (int a = 0; a < dims; ++a)
        for (int b = 0; b <= a; ++b) lower.push_back(l[static_cast<std::size_t>(a) * dims + b]);
      j["cholesky_lower"] = std::move(lower);
    }
    comps.push_back(std::move(j));
  }
  return {{"covariance", full ? "full" : "diag"},
          {"log_likelihood", log_likelihood},
          {"bic", bic},
          {"components", std::move(comps)}};
}

namespace {

std::vector<double> finite_numbers(const nlohmann::json& j, const char* key, std::size_t size,
                                   const std::string& context) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != size)
    throw Error(context + ": '" + key + "' must be a list of " + std::to_string(size) + " numbers");
  std::vector<double> v;
  for (const auto& x : j[key]) {
    if (!x.is_number() || !std::isfinite(x.get<double>()))
      throw Error(context + ": '" + key + "' holds a value that is not a finite number");
    v.push_back(x.get<double>());
  }
  return v;
}

}  // namespace

GaussianMixture GaussianMixture::from_json(const nlohmann::json& j, int dims,
                                           const std::string& context) {
  if (!j.is_object() || !j.contains("components") || !j["components"].is_array() ||
      !j.contains("covariance") || !j["covariance"].is_string())
    throw Error(context + ": expected an object with 'covariance' and 'components'");
  GaussianMixture g;
  g.dims = dims;
  const std::string cov = j["covariance"].get<std::string>();
  if (cov != "diag" && cov != "full") throw Error(context + ": covariance '" + cov + "'");
  g.full = cov == "full";
  g.log_likelihood = j.value("log_likelihood", 0.0);
  g.bic = j.value("bic", 0.0);
  double total = 0;
  for (std::size_t c = 0; c < j["components"].size(); ++c) {
    const auto& cj = j["components"][c];
    const std::string where = context + " component " + std::to_string(c);
    const double w = cj.is_object() && cj.contains("weight") && cj["weight"].is_number()
                         ? cj["weight"].get<double>()
                         : -1;
    if (!(w > 0 && w <= 1)) throw Error(where + ": 'weight' must be in (0, 1]");
    g.weights.push_back(w);
    total += w;
    auto m = finite_numbers(cj, "mean", static_cast<std::size_t>(dims), where);
    g.means.insert(g.means.end(), m.begin(), m.end());
    if (!g.full) {
      auto s = finite_numbers(cj, "std", static_cast<std::size_t>(dims), where);
      for (double v : s)
        if (v <= 0) throw Error(where + ": 'std' must be positive");
      g.factors.insert(g.factors.end(), s.begin(), s.end());
      continue;
    }
    auto lower = finite_numbers(cj, "cholesky_lower",
                                static_cast<std::size_t>(dims) * (dims + 1) / 2, where);
    std::vector<double> l(static_cast<std::size_t>(dims) * dims, 0.0);
    std::size_t at = 0;
    for (int a = 0; a < dims; ++a)
      for (int b = 0; b <= a; ++b) l[static_cast<std::size_t>(a) * dims + b] = lower[at++];
    for (int a = 0; a < dims; ++a)
      if (l[static_cast<std::size_t>(a) * dims + a] <= 0)
        throw Error(where + ": 'cholesky_lower' needs a positive diagonal");
    g.factors.insert(g.factors.end(), l.begin(), l.end());
  }
  if (!g.weights.empty() && std::abs(total - 1) > 1e-6)
    throw Error(context + ": the component weights sum to " + std::to_string(total) + ", not 1");
  return g;
}

}  // namespace natlab
