// The mixture prior over classes: one Gaussian mixture per class of the training clips
// (generator/latent_prior.hpp).
#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "generator/latent_prior.hpp"
#include "generator/mixture_detail.hpp"

namespace natlab {

using namespace mixture_detail;

int LatentPrior::class_index(const std::string& name) const {
  for (std::size_t c = 0; c < classes.size(); ++c)
    if (classes[c] == name) return static_cast<int>(c);
  return -1;
}

int LatentPrior::require_class(const std::string& name) const {
  const int c = class_index(name);
  if (c >= 0 && mixtures[static_cast<std::size_t>(c)].components() > 0) return c;
  std::string known;
  for (std::size_t k = 0; k < classes.size(); ++k)
    if (mixtures[k].components() > 0) known += (known.empty() ? "" : ", ") + classes[k];
  throw Error("'" + name + "' is not a class of the model's training clips (" + known + ")");
}

std::vector<int> LatentPrior::draw_classes(int n, const std::vector<std::string>& allowed,
                                           std::uint64_t seed) const {
  std::vector<double> share(classes.size(), 0.0);
  if (allowed.empty()) {
    for (std::size_t c = 0; c < classes.size(); ++c)
      if (mixtures[c].components() > 0) share[c] = clips[c];
  } else {
    for (const auto& name : allowed) {
      const int c = require_class(name);
      share[static_cast<std::size_t>(c)] = clips[static_cast<std::size_t>(c)];
    }
  }
  double total = 0;
  for (double s : share) total += s;
  if (total <= 0) throw Error("the latent prior has no class with training clips");
  Random rng(mix(seed, 0xC1A55));
  std::vector<int> out;
  for (int i = 0; i < n; ++i) {
    double u = rng.uniform() * total;
    std::size_t c = 0;
    while (c + 1 < share.size() && (share[c] == 0 || u >= share[c])) u -= share[c++];
    while (share[c] == 0) --c;  // rounding past the last class with a share
    out.push_back(static_cast<int>(c));
  }
  return out;
}

double LatentPrior::log_density(const double* z) const {
  double total = 0;
  for (std::size_t c = 0; c < classes.size(); ++c)
    if (mixtures[c].components() > 0) total += clips[c];
  std::vector<double> lp;
  for (std::size_t c = 0; c < classes.size(); ++c)
    if (mixtures[c].components() > 0)
      lp.push_back(std::log(clips[c] / total) + mixtures[c].log_density(z));
  if (lp.empty()) throw Error("the latent prior has no class with training clips");
  return log_sum_exp(lp);
}

std::vector<float> LatentPrior::draw(const std::vector<int>& which, std::uint64_t seed) const {
  std::vector<float> z;
  z.reserve(which.size() * static_cast<std::size_t>(dims));
  std::vector<double> one(static_cast<std::size_t>(dims));
  for (std::size_t i = 0; i < which.size(); ++i) {
    const int c = which[i];
    if (c < 0 || static_cast<std::size_t>(c) >= mixtures.size() ||
        mixtures[static_cast<std::size_t>(c)].components() == 0)
      throw Error("the latent prior has no mixture for class " + std::to_string(c));
    Random rng(mix(seed, i));  // one stream per sample: sample i does not depend on the others
    mixtures[static_cast<std::size_t>(c)].draw(
        rng.uniform(), [&] { return rng.normal(); }, one.data());
    for (double v : one) z.push_back(static_cast<float>(v));
  }
  return z;
}

nlohmann::json LatentPrior::to_json() const {
  nlohmann::json per_class = nlohmann::json::array();
  for (std::size_t c = 0; c < classes.size(); ++c)
    per_class.push_back(
        {{"class", classes[c]}, {"clips", clips[c]}, {"mixture", mixtures[c].to_json()}});
  return {{"format", kLatentPriorFormat},
          {"version", kLatentPriorVersion},
          {"dims", dims},
          {"covariance", covariance},
          {"dataset_fingerprint", dataset_fingerprint},
          {"classes", std::move(per_class)}};
}

nlohmann::json LatentPrior::summary() const {
  nlohmann::json per_class = nlohmann::json::object();
  int total = 0;
  for (std::size_t c = 0; c < classes.size(); ++c) {
    per_class[classes[c]] = {{"clips", clips[c]}, {"components", mixtures[c].components()}};
    total += mixtures[c].components();
  }
  return {{"covariance", covariance},
          {"dataset_fingerprint", dataset_fingerprint},
          {"components", total},
          {"classes", std::move(per_class)}};
}

LatentPrior LatentPrior::from_json(const nlohmann::json& j, int dims, const std::string& context) {
  if (!j.is_object() || j.value("format", std::string()) != kLatentPriorFormat)
    throw Error(context + ": not a " + std::string(kLatentPriorFormat));
  if (!j.contains("version") || j["version"] != kLatentPriorVersion)
    throw Error(context + ": unsupported version " +
                (j.contains("version") ? j["version"].dump() : "(none)"));
  if (!j.contains("dims") || j["dims"] != dims)
    throw Error(context + ": fitted to latents of " +
                (j.contains("dims") ? j["dims"].dump() : "?") + " dimensions, the model has " +
                std::to_string(dims));
  if (!j.contains("classes") || !j["classes"].is_array())
    throw Error(context + ": 'classes' must be a list");
  LatentPrior p;
  p.dims = dims;
  p.covariance = j.value("covariance", std::string("diag"));
  p.dataset_fingerprint = j.value("dataset_fingerprint", std::string());
  for (std::size_t c = 0; c < j["classes"].size(); ++c) {
    const auto& cj = j["classes"][c];
    const std::string where = context + " class " + std::to_string(c);
    if (!cj.is_object() || !cj.contains("class") || !cj["class"].is_string() ||
        !cj.contains("clips") || !cj["clips"].is_number_integer() || cj["clips"].get<int>() < 0)
      throw Error(where + ": expected 'class' (a name), 'clips' (a count) and 'mixture'");
    p.classes.push_back(cj["class"].get<std::string>());
    p.clips.push_back(cj["clips"].get<int>());
    p.mixtures.push_back(GaussianMixture::from_json(cj.value("mixture", nlohmann::json()), dims,
                                                    where + " (" + p.classes.back() + ")"));
  }
  return p;
}

LatentPrior fit_latent_prior(const std::vector<float>& mu, int n, int dims,
                             const std::vector<int>& labels,
                             const std::vector<std::string>& label_names,
                             const MixtureOptions& options) {
  options.validate();
  if (labels.size() != static_cast<std::size_t>(n) ||
      mu.size() != static_cast<std::size_t>(n) * dims)
    throw Error("fit_latent_prior: inconsistent shapes");
  std::vector<double> all(mu.begin(), mu.end());
  MixtureOptions o = options;
  if (o.reference_variance.empty()) o.reference_variance = data_variance(all, n, dims);
  LatentPrior p;
  p.dims = dims;
  p.covariance = options.covariance;
  p.classes = label_names;
  for (std::size_t c = 0; c < label_names.size(); ++c) {
    std::vector<double> x;
    int count = 0;
    for (int i = 0; i < n; ++i)
      if (labels[static_cast<std::size_t>(i)] == static_cast<int>(c)) {
        x.insert(x.end(), all.begin() + static_cast<std::ptrdiff_t>(i) * dims,
                 all.begin() + static_cast<std::ptrdiff_t>(i + 1) * dims);
        ++count;
      }
    p.clips.push_back(count);
    o.seed = mix(options.seed, c);
    GaussianMixture none;
    none.dims = dims;
    p.mixtures.push_back(count ? select_mixture(x, count, dims, o) : none);
  }
  int fitted = 0;
  for (int c : p.clips) fitted += c;
  if (fitted == 0) throw Error("fit_latent_prior: no clip has a class");
  return p;
}

std::vector<std::string> matching_class_mix(const std::vector<std::string>& reference, int n) {
  if (reference.empty()) throw Error("no reference clips to match the class mix of");
  std::vector<std::string> names;
  std::vector<int> counts;
  for (const auto& r : reference) {
    auto it = std::find(names.begin(), names.end(), r);
    if (it == names.end()) {
      names.push_back(r);
      counts.push_back(1);
    } else {
      ++counts[static_cast<std::size_t>(it - names.begin())];
    }
  }
  const double m = static_cast<double>(reference.size());
  std::vector<int> take(names.size());
  std::vector<std::pair<double, std::size_t>> rest;  // (−remainder, order)
  int given = 0;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const double exact = n * counts[c] / m;
    take[c] = static_cast<int>(std::floor(exact));
    given += take[c];
    rest.emplace_back(-(exact - take[c]), c);
  }
  std::stable_sort(rest.begin(), rest.end());
  for (std::size_t r = 0; given < n; ++r, ++given) ++take[rest[r % rest.size()].second];
  std::vector<std::string> out;
  for (std::size_t c = 0; c < names.size(); ++c)
    for (int k = 0; k < take[c]; ++k) out.push_back(names[c]);
  return out;
}

}  // namespace natlab
