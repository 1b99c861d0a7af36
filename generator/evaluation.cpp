// What a trained model is worth: the loss terms, joint error in millimetres, the sampling rules
// (prior, aggregate posterior) and `evaluate`, with k-NN accuracy and the naturalness cues of
// What participants would see.
#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "core/median.hpp"
#include "generator/model.hpp"
#include "generator/sample_check.hpp"
#include "generator/vae.hpp"
#include "motion/naturalness_cues.hpp"

namespace natlab {

// ---------------------------------------------------------------- loss and evaluation

LossTerms vae_loss(const std::vector<float>& x, const std::vector<float>& recon,
                   const std::vector<float>& mu, const std::vector<float>& logvar, int n,
                   double alpha, int window, double velocity_weight) {
  if (n <= 0 || window <= 0 || x.size() != recon.size() ||
      x.size() % (static_cast<std::size_t>(n) * window) != 0 || mu.size() != logvar.size() ||
      mu.size() % static_cast<std::size_t>(n) != 0)
    throw Error("vae_loss: inconsistent shapes");
  auto l = static_cast<std::int64_t>(mu.size()) / n;
  auto k = static_cast<std::int64_t>(x.size()) / n / window;
  torch::NoGradGuard no_grad;
  auto t =
      detail::loss_terms(to_tensor(x, {n, window, k}).to(torch::kFloat64),
                         to_tensor(recon, {n, window, k}).to(torch::kFloat64),
                         to_tensor(mu, {n, l}).to(torch::kFloat64),
                         to_tensor(logvar, {n, l}).to(torch::kFloat64), alpha, velocity_weight);
  return {t.total.item<double>(), t.recon.item<double>(), t.kl.item<double>(),
          t.velocity.item<double>()};
}

double joint_error_mm(const std::vector<float>& a, const std::vector<float>& b, int n, int window,
                      int dims) {
  const int joints = std::min(21, dims / 3);
  double sum = 0;
  long count = 0;
  for (int i = 0; i < n; ++i)
    for (int t = 0; t < window; ++t) {
      std::size_t base = (static_cast<std::size_t>(i) * static_cast<std::size_t>(window) +
                          static_cast<std::size_t>(t)) *
                         static_cast<std::size_t>(dims);
      for (int j = 0; j < joints; ++j) {
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
          double d = a[base + static_cast<std::size_t>(3 * j + k)] -
                     b[base + static_cast<std::size_t>(3 * j + k)];
          d2 += d * d;
        }
        sum += std::sqrt(d2);
        ++count;
      }
    }
  return count ? 1000.0 * sum / static_cast<double>(count) : 0.0;
}

namespace {
std::vector<float> gather_clips(const Dataset& ds, const std::vector<int>& idx) {
  std::vector<float> out;
  out.reserve(idx.size() * ds.clip_floats());
  for (int i : idx) out.insert(out.end(), ds.clip(i), ds.clip(i) + ds.clip_floats());
  return out;
}
}  // namespace

// ---------------------------------------------------------------- sampling rules

nlohmann::json LatentGaussian::to_json() const {
  double mean_norm = 0, variance = 0;
  for (double m : mean) mean_norm += m * m;
  for (int i = 0; i < dims; ++i)
    for (int k = 0; k <= i; ++k)
      variance += cholesky[static_cast<std::size_t>(i * dims + k)] *
                  cholesky[static_cast<std::size_t>(i * dims + k)];
  return {{"dims", dims}, {"mean_norm", std::sqrt(mean_norm)}, {"total_variance", variance}};
}

namespace {

// Mean and Cholesky factor of the covariance of n latent means (n × L).
LatentGaussian fit_latent_gaussian(const std::vector<float>& mu, int n, int L) {
  if (n < 2) throw Error("the aggregate posterior needs at least 2 training clips");
  LatentGaussian g;
  g.dims = L;
  g.mean.assign(static_cast<std::size_t>(L), 0.0);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < L; ++k)
      g.mean[static_cast<std::size_t>(k)] += mu[static_cast<std::size_t>(i * L + k)] / n;
  std::vector<double> cov(static_cast<std::size_t>(L * L), 0.0);
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < L; ++a) {
      double da = mu[static_cast<std::size_t>(i * L + a)] - g.mean[static_cast<std::size_t>(a)];
      for (int b = 0; b <= a; ++b)
        cov[static_cast<std::size_t>(a * L + b)] +=
            da * (mu[static_cast<std::size_t>(i * L + b)] - g.mean[static_cast<std::size_t>(b)]) /
            (n - 1);
    }
  // Cholesky (lower), with a small ridge so a latent dimension the encoder never uses stays valid.
  g.cholesky.assign(static_cast<std::size_t>(L * L), 0.0);
  for (int a = 0; a < L; ++a)
    for (int b = 0; b <= a; ++b) {
      double sum = cov[static_cast<std::size_t>(a * L + b)] + (a == b ? 1e-6 : 0.0);
      for (int k = 0; k < b; ++k)
        sum -= g.cholesky[static_cast<std::size_t>(a * L + k)] *
               g.cholesky[static_cast<std::size_t>(b * L + k)];
      if (a == b)
        g.cholesky[static_cast<std::size_t>(a * L + a)] = std::sqrt(std::max(sum, 1e-12));
      else
        g.cholesky[static_cast<std::size_t>(a * L + b)] =
            sum / g.cholesky[static_cast<std::size_t>(b * L + b)];
    }
  return g;
}

// z = mean + L·ε for the n standard-normal draws of Model::sample_latents.
std::vector<float> draw_from(const LatentGaussian& g, const std::vector<float>& eps, int n) {
  const int L = g.dims;
  std::vector<float> z(eps.size());
  for (int i = 0; i < n; ++i)
    for (int a = 0; a < L; ++a) {
      double v = g.mean[static_cast<std::size_t>(a)];
      for (int k = 0; k <= a; ++k)
        v += g.cholesky[static_cast<std::size_t>(a * L + k)] *
             eps[static_cast<std::size_t>(i * L + k)];
      z[static_cast<std::size_t>(i * L + a)] = static_cast<float>(v);
    }
  return z;
}

}  // namespace

LatentGaussian fit_aggregate_posterior(const Model& model, const Dataset& ds) {
  model.check_compatible(ds);
  auto idx = ds.indices(false);
  const int n = static_cast<int>(idx.size());
  if (n < 2) throw Error("the aggregate posterior needs at least 2 training clips");
  std::vector<float> mu, lv;
  model.encode(model.normalise(gather_clips(ds, idx).data(), n), n, mu, lv);
  return fit_latent_gaussian(mu, n, model.config().latent);
}

LatentPrior fit_mixture_prior(const Model& model, const Dataset& ds,
                              const MixtureOptions& options) {
  model.check_compatible(ds);
  auto idx = ds.indices(false);
  const int n = static_cast<int>(idx.size());
  if (n < 1) throw Error("the mixture prior needs training clips");
  std::vector<float> mu, lv;
  model.encode(model.normalise(gather_clips(ds, idx).data(), n), n, mu, lv);
  std::vector<int> labels;
  for (int i : idx) labels.push_back(ds.labels[static_cast<std::size_t>(i)]);
  LatentPrior prior =
      fit_latent_prior(mu, n, model.config().latent, labels, ds.label_names, options);
  prior.dataset_fingerprint = ds.fingerprint();
  return prior;
}

nlohmann::json mixture_log_likelihoods(const Model& model, const Dataset& ds,
                                       const LatentPrior& prior) {
  model.check_compatible(ds);
  const int L = model.config().latent;
  const auto train_idx = ds.indices(false);
  std::vector<float> tmu, tlv;
  model.encode(
      model.normalise(gather_clips(ds, train_idx).data(), static_cast<int>(train_idx.size())),
      static_cast<int>(train_idx.size()), tmu, tlv);
  const LatentGaussian aggregate = fit_latent_gaussian(tmu, static_cast<int>(train_idx.size()), L);
  GaussianMixture one;  // the aggregate Gaussian as a mixture of one full component
  one.dims = L, one.full = true, one.weights = {1.0}, one.means = aggregate.mean,
  one.factors = aggregate.cholesky;
  nlohmann::json out;
  for (bool test : {false, true}) {
    const auto idx = ds.indices(test);
    if (idx.empty()) continue;
    const int n = static_cast<int>(idx.size());
    std::vector<float> mu, lv;
    model.encode(model.normalise(gather_clips(ds, idx).data(), n), n, mu, lv);
    double mix = 0, own = 0, agg = 0, normal = 0;
    int own_n = 0;
    for (int i = 0; i < n; ++i) {
      const std::vector<double> z(mu.begin() + static_cast<std::ptrdiff_t>(i) * L,
                                  mu.begin() + static_cast<std::ptrdiff_t>(i + 1) * L);
      mix += prior.log_density(z.data());
      agg += one.log_density(z.data());
      for (double v : z) normal += -0.5 * (1.8378770664093454836 + v * v);
      const int label = ds.labels[static_cast<std::size_t>(idx[static_cast<std::size_t>(i)])];
      if (label >= 0 && static_cast<std::size_t>(label) < prior.mixtures.size() &&
          prior.mixtures[static_cast<std::size_t>(label)].components() > 0) {
        own += prior.mixtures[static_cast<std::size_t>(label)].log_density(z.data());
        ++own_n;
      }
    }
    out[test ? "test" : "train"] = {{"clips", n},
                                    {"mixture", mix / n},
                                    {"mixture_own_class", own_n ? own / own_n : 0.0},
                                    {"aggregate", agg / n},
                                    {"standard_normal", normal / n}};
  }
  return out;
}

namespace {
const LatentPrior& require_prior(const Model& model) {
  const LatentPrior* prior = model.latent_prior();
  if (!prior)
    throw Error(
        "sampling 'mixture' needs the mixture prior, and this model has none: fit it with "
        "`natlab prior fit MODEL --dataset D` (natlab train fits it at its end)");
  return *prior;
}
}  // namespace

std::vector<float> draw_mixture_latents(const Model& model, const std::vector<std::string>& classes,
                                        std::uint64_t seed) {
  const LatentPrior& prior = require_prior(model);
  std::vector<int> which;
  for (const auto& c : classes) which.push_back(prior.require_class(c));
  return prior.draw(which, seed);
}

std::vector<float> draw_latents(const Model& model, const std::string& rule, int n,
                                std::uint64_t seed, const Dataset* ds,
                                const std::vector<std::string>& classes) {
  if (rule == "mixture") {
    const LatentPrior& prior = require_prior(model);
    return prior.draw(prior.draw_classes(n, classes, seed), seed);
  }
  if (rule != "prior" && rule != "aggregate")
    throw Error("unknown sampling rule '" + rule + "' (expected prior, aggregate or mixture)");
  if (!classes.empty())
    throw Error("drawing from chosen classes needs sampling 'mixture', not '" + rule + "'");
  std::vector<float> eps = model.sample_latents(n, seed);
  if (rule == "prior") return eps;
  if (!ds) throw Error("sampling from the aggregate posterior needs the training dataset");
  return draw_from(fit_aggregate_posterior(model, *ds), eps, n);
}

namespace {

// Median cues and the spread of a set of clips (un-normalised, N × T × D), each decoded from the
// origin as a stimulus is.
nlohmann::json motion_summary(const std::vector<float>& clips, int n, const ModelConfig& c,
                              double fps) {
  std::vector<Motion> motions;
  for (int i = 0; i < n; ++i)
    motions.push_back(decode_motion(clips.data() + static_cast<std::size_t>(i) * c.window * c.dims,
                                    c.window, fps));
  std::vector<double> planted, high, jitter, bones, frozen;
  std::vector<const Motion*> pointers;
  for (const auto& m : motions) {
    auto cue = measure_cues(m);
    planted.push_back(cue.planted_foot_speed);
    high.push_back(cue.high_frequency_share);
    jitter.push_back(cue.root_jitter);
    bones.push_back(cue.bone_length_cv);
    frozen.push_back(cue.frozen_frames);
    pointers.push_back(&m);
  }
  int with_frozen = 0;
  for (double f : frozen) with_frozen += f > 0;
  return {{"motions", n},
          {"planted_foot_speed_m_per_s", median(planted)},
          {"high_frequency_share", median(high)},
          {"root_jitter_m_per_s2", median(jitter)},
          {"bone_length_cv", median(bones)},
          {"motions_with_frozen_frames", with_frozen},
          {"spread_mm", mean_pairwise_distance_mm(pointers)}};
}

}  // namespace

static nlohmann::json evaluate_motion(const Model& model, const Dataset& ds,
                                      const std::vector<int>& test_idx,
                                      const std::vector<float>& test_raw,
                                      const std::vector<float>& test_recon,
                                      const LatentGaussian& aggregate) {
  const auto& c = model.config();
  const std::size_t clip = static_cast<std::size_t>(c.window) * static_cast<std::size_t>(c.dims);
  // Orig: the clean test clips (not padded), at most 60 of them, as the stimulus builder picks.
  std::vector<float> orig, recon_clean;
  auto recon_raw = model.unnormalise(test_recon);
  int n_orig = 0;
  for (std::size_t i = 0; i < test_idx.size() && n_orig < 60; ++i) {
    if (ds.provenance[static_cast<std::size_t>(test_idx[i])].padded) continue;
    orig.insert(orig.end(), test_raw.begin() + static_cast<std::ptrdiff_t>(i * clip),
                test_raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * clip));
    recon_clean.insert(recon_clean.end(), recon_raw.begin() + static_cast<std::ptrdiff_t>(i * clip),
                       recon_raw.begin() + static_cast<std::ptrdiff_t>((i + 1) * clip));
    ++n_orig;
  }
  const int n_gen = 60;
  auto gen = model.unnormalise(model.decode(draw_latents(model, "prior", n_gen, 1), n_gen));
  auto gen_aggregate = model.unnormalise(
      model.decode(draw_from(aggregate, model.sample_latents(n_gen, 1), n_gen), n_gen));
  nlohmann::json j;
  j["orig"] = motion_summary(orig, n_orig, c, ds.fps);
  j["recon"] = motion_summary(recon_clean, n_orig, c, ds.fps);
  j["gen"] = motion_summary(gen, n_gen, c, ds.fps);
  j["gen_aggregate"] = motion_summary(gen_aggregate, n_gen, c, ds.fps);
  const double orig_spread = j["orig"]["spread_mm"].get<double>();
  j["gen"]["spread_ratio"] = j["gen"]["spread_mm"].get<double>() / orig_spread;
  j["gen_aggregate"]["spread_ratio"] = j["gen_aggregate"]["spread_mm"].get<double>() / orig_spread;
  return j;
}

Evaluation evaluate(const Model& model, const Dataset& ds, int knn_k, const SampleCheck& check) {
  model.check_compatible(ds);
  if (knn_k < 1) throw Error("k-NN needs k >= 1");
  const auto& c = model.config();
  auto test_idx = ds.indices(true);
  auto train_idx = ds.indices(false);
  if (test_idx.empty()) throw Error("dataset has no test clips");
  Evaluation ev;
  ev.test_clips = static_cast<int>(test_idx.size());
  ev.train_clips = static_cast<int>(train_idx.size());
  ev.classes = static_cast<int>(ds.label_names.size());
  ev.knn_k = knn_k;
  const int nt = ev.test_clips;

  auto raw = gather_clips(ds, test_idx);
  auto x = model.normalise(raw.data(), nt);
  std::vector<float> mu, lv;
  model.encode(x, nt, mu, lv);
  auto recon = model.decode(mu, nt);
  double se = 0, se_root = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    double d = recon[i] - x[i];
    se += d * d;
    if (static_cast<int>(i % static_cast<std::size_t>(c.dims)) >= c.dims - 3) se_root += d * d;
  }
  ev.recon_mse = se / static_cast<double>(x.size());
  ev.root_velocity_mse = se_root / (static_cast<double>(x.size()) / c.dims * 3);
  // Per clip, then per class; every clip has the same number of joint positions, so the overall
  // error is the mean of the clips'.
  const auto recon_raw = model.unnormalise(recon);
  const std::size_t clip = ds.clip_floats();
  double sum_mm = 0;
  for (int i = 0; i < nt; ++i) {
    const auto at = static_cast<std::ptrdiff_t>(static_cast<std::size_t>(i) * clip);
    const std::vector<float> a(raw.begin() + at,
                               raw.begin() + at + static_cast<std::ptrdiff_t>(clip));
    const std::vector<float> b(recon_raw.begin() + at,
                               recon_raw.begin() + at + static_cast<std::ptrdiff_t>(clip));
    const double mm = joint_error_mm(a, b, 1, c.window, c.dims);
    sum_mm += mm;
    const int label = ds.labels[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])];
    const std::string name = label >= 0 && static_cast<std::size_t>(label) < ds.label_names.size()
                                 ? ds.label_names[static_cast<std::size_t>(label)]
                                 : std::to_string(label);
    auto& e = ev.recon_mm_by_class[name];
    e.recon_mm += (mm - e.recon_mm) / ++e.clips;  // running mean
  }
  ev.recon_mm = sum_mm / nt;
  double kl = 0;
  for (std::size_t i = 0; i < mu.size(); ++i)
    kl += -0.5 * (1 + lv[i] - mu[i] * mu[i] - std::exp(lv[i]));
  ev.kl = kl / nt;
  if (train_idx
          .empty()) {  // e.g. a take from another rig, all of it evaluated: reconstruction only
    ev.knn_accuracy = ev.knn_accuracy_other_takes = std::nan("");
    return ev;
  }

  // k-NN of test means against training means.
  auto train_raw = gather_clips(ds, train_idx);
  std::vector<float> tmu, tlv;
  model.encode(model.normalise(train_raw.data(), ev.train_clips), ev.train_clips, tmu, tlv);
  const std::size_t L = static_cast<std::size_t>(c.latent);
  std::map<int, int> train_counts;
  for (int i : train_idx) ++train_counts[ds.labels[static_cast<std::size_t>(i)]];
  int majority = std::max_element(train_counts.begin(), train_counts.end(), [](auto& a, auto& b) {
                   return a.second < b.second;
                 })->first;
  int correct = 0, correct_other = 0, majority_hits = 0;
  std::vector<std::pair<double, int>> all, other;
  // The majority label of the k nearest (ties: the label met first).
  auto vote = [](std::vector<std::pair<double, int>>& dist, int knn) {
    int k = std::min<int>(knn, static_cast<int>(dist.size()));
    if (k == 0) return -1;
    std::partial_sort(dist.begin(), dist.begin() + k, dist.end());
    std::map<int, std::pair<int, double>> votes;  // label → (count, first distance rank)
    for (int r = 0; r < k; ++r) {
      auto& v = votes[dist[static_cast<std::size_t>(r)].second];
      if (v.first == 0) v.second = r;
      ++v.first;
    }
    int best = -1, best_count = -1;
    double best_rank = 0;
    for (auto& [label, v] : votes)
      if (v.first > best_count || (v.first == best_count && v.second < best_rank)) {
        best = label, best_count = v.first, best_rank = v.second;
      }
    return best;
  };
  for (int i = 0; i < nt; ++i) {
    all.clear();
    other.clear();
    const int take =
        ds.provenance[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])].source;
    for (std::size_t j = 0; j < train_idx.size(); ++j) {
      double d = 0;
      for (std::size_t k = 0; k < L; ++k) {
        double e = mu[static_cast<std::size_t>(i) * L + k] - tmu[j * L + k];
        d += e * e;
      }
      std::pair<double, int> entry{d, ds.labels[static_cast<std::size_t>(train_idx[j])]};
      all.push_back(entry);
      if (ds.provenance[static_cast<std::size_t>(train_idx[j])].source != take)
        other.push_back(entry);
    }
    int truth = ds.labels[static_cast<std::size_t>(test_idx[static_cast<std::size_t>(i)])];
    correct += vote(all, knn_k) == truth;
    correct_other += vote(other, knn_k) == truth;
    majority_hits += majority == truth;
  }
  ev.knn_accuracy = static_cast<double>(correct) / nt;
  ev.knn_accuracy_other_takes = static_cast<double>(correct_other) / nt;
  ev.chance_majority = static_cast<double>(majority_hits) / nt;
  ev.chance_uniform = ev.classes ? 1.0 / ev.classes : 0.0;
  ev.motion = evaluate_motion(model, ds, test_idx, raw, recon,
                              fit_latent_gaussian(tmu, ev.train_clips, c.latent));
  ev.samples = check_samples(model, ds, check);
  // The goals for generated motion, on the raw model output (no foot lock).
  const auto& gen = ev.motion["gen"];
  auto goal = [](double value, const char* op, double target) {
    bool met = std::string(op) == "<=" ? value <= target : value >= target;
    return nlohmann::json{{"value", value},
                          {"target", std::string(op) + " " + std::to_string(target).substr(0, 4)},
                          {"met", met}};
  };
  ev.motion["goals"] = {
      {"gen_high_frequency_share", goal(gen["high_frequency_share"].get<double>(), "<=", 0.05)},
      {"gen_planted_foot_speed_m_per_s",
       goal(gen["planted_foot_speed_m_per_s"].get<double>(), "<=", 0.05)},
      {"test_recon_mm_unseen_takes", goal(ev.recon_mm, "<=", 20)},
      {"gen_spread_ratio", goal(gen["spread_ratio"].get<double>(), ">=", 0.6)},
      {"orig_motions_with_frozen_frames",
       goal(ev.motion["orig"]["motions_with_frozen_frames"].get<double>(), "<=", 0)},
      {"knn_accuracy_other_takes", goal(ev.knn_accuracy_other_takes, ">=", 0.61)}};
  return ev;
}

}  // namespace natlab
