// The mixture prior (generator/latent_prior.hpp) on synthetic data, its file round trip, and the
// [stimuli.gen] protocol keys.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "generator/latent_prior.hpp"
#include "generator/model.hpp"
#include "generator/protocol.hpp"
#include "generator/stimulus_set.hpp"
#include "motion/dataset_builder.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

struct Component {
  double weight;
  std::vector<double> mean, sd;
};

// n points of a diagonal mixture, components in the order given, drawn with a fixed generator.
std::vector<double> sample_mixture(const std::vector<Component>& comps, int n, std::uint64_t seed,
                                   std::vector<int>* which = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> x;
  for (int i = 0; i < n; ++i) {
    double r = u(rng);
    std::size_t k = 0;
    while (k + 1 < comps.size() && r >= comps[k].weight) r -= comps[k++].weight;
    for (std::size_t d = 0; d < comps[k].mean.size(); ++d)
      x.push_back(comps[k].mean[d] + comps[k].sd[d] * g(rng));
    if (which) which->push_back(static_cast<int>(k));
  }
  return x;
}

const std::vector<Component> kThree = {
    {0.5, {0, 0, 0}, {1, 0.5, 1}}, {0.3, {8, 0, -4}, {0.5, 1, 1}}, {0.2, {0, 9, 5}, {1, 1, 0.3}}};

// The fitted component nearest to a true mean.
int nearest_component(const GaussianMixture& g, const std::vector<double>& mean) {
  int best = 0;
  double best_d = 1e300;
  for (int k = 0; k < g.components(); ++k) {
    double d = 0;
    for (int j = 0; j < g.dims; ++j)
      d += std::pow(
          g.means[static_cast<std::size_t>(k * g.dims + j)] - mean[static_cast<std::size_t>(j)], 2);
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

TEST(LatentPrior, EmRecoversAKnownMixture) {
  const auto x = sample_mixture(kThree, 3000, 7);
  MixtureOptions o;
  o.covariance = "diag";
  o.shrinkage = 0;  // the plain maximum-likelihood estimate
  const GaussianMixture g = fit_mixture(x, 3000, 3, 3, o);
  ASSERT_EQ(g.components(), 3);
  std::set<int> used;
  for (const auto& c : kThree) {
    const int k = nearest_component(g, c.mean);
    used.insert(k);
    EXPECT_NEAR(g.weights[static_cast<std::size_t>(k)], c.weight, 0.03);
    for (int j = 0; j < 3; ++j) {
      EXPECT_NEAR(g.means[static_cast<std::size_t>(k * 3 + j)], c.mean[static_cast<std::size_t>(j)],
                  0.1);
      EXPECT_NEAR(g.factors[static_cast<std::size_t>(k * 3 + j)], c.sd[static_cast<std::size_t>(j)],
                  0.1 * c.sd[static_cast<std::size_t>(j)]);
    }
  }
  EXPECT_EQ(used.size(), 3u);  // one fitted component per true one
}

TEST(LatentPrior, FullCovarianceRecoversACorrelation) {
  // y = x + small noise: correlation the diagonal model cannot express.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  std::vector<double> x;
  for (int i = 0; i < 2000; ++i) {
    const double a = g(rng);
    x.push_back(a);
    x.push_back(a + 0.1 * g(rng));
  }
  MixtureOptions o;
  o.covariance = "full";
  const GaussianMixture full = fit_mixture(x, 2000, 2, 1, o);
  // L = [[1, 0], [1, 0.1]] for covariance [[1, 1], [1, 1.01]].
  EXPECT_NEAR(full.factors[0], 1.0, 0.05);
  EXPECT_NEAR(full.factors[2], 1.0, 0.05);
  EXPECT_NEAR(full.factors[3], 0.1, 0.01);
  o.covariance = "diag";
  const GaussianMixture diag = fit_mixture(x, 2000, 2, 1, o);
  EXPECT_GT(full.log_likelihood, diag.log_likelihood + 1000);
}

TEST(LatentPrior, BicPicksTheNumberOfComponents) {
  MixtureOptions o;
  o.covariance = "diag";
  o.max_components = 5;
  std::vector<double> bic;
  const auto x = sample_mixture(kThree, 900, 11);
  EXPECT_EQ(select_mixture(x, 900, 3, o, &bic).components(), 3);
  EXPECT_EQ(bic.size(), 5u);
  const std::vector<Component> two = {{0.6, {0, 0}, {1, 1}}, {0.4, {6, 6}, {1, 1}}};
  const auto y = sample_mixture(two, 500, 12);
  EXPECT_EQ(select_mixture(y, 500, 2, o).components(), 2);
  o.covariance = "full";
  EXPECT_EQ(select_mixture(y, 500, 2, o).components(), 2);
  const std::vector<Component> one = {{1.0, {1, 2}, {1, 3}}};
  EXPECT_EQ(select_mixture(sample_mixture(one, 500, 13), 500, 2, o).components(), 1);
}

LatentPrior two_class_prior(const std::string& covariance) {
  const std::vector<Component> classes = {{0.5, {-5, 0, 0, 0}, {0.5, 0.5, 0.5, 0.5}},
                                          {0.5, {5, 0, 0, 0}, {0.5, 0.5, 0.5, 0.5}}};
  std::vector<int> labels;
  const auto x = sample_mixture(classes, 400, 5, &labels);
  std::vector<float> mu(x.begin(), x.end());
  MixtureOptions o;
  o.covariance = covariance;
  return fit_latent_prior(mu, 400, 4, labels, {"walk", "wave", "unused"}, o);
}

TEST(LatentPrior, ClassesDrawNearTheirClassAndSeedsReproduce) {
  const LatentPrior p = two_class_prior("diag");
  EXPECT_EQ(p.mixtures[2].components(), 0);  // a class without clips has no mixture
  const auto walk = p.draw(p.draw_classes(50, {"walk"}, 1), 1);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_LT(walk[i * 4], -2) << i;
  const auto wave = p.draw(p.draw_classes(50, {"wave"}, 1), 1);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_GT(wave[i * 4], 2) << i;
  // Unrestricted: both classes, by their share of the clips.
  const auto both = p.draw_classes(400, {}, 2);
  const auto walks = std::count(both.begin(), both.end(), 0);
  EXPECT_GT(walks, 150);
  EXPECT_LT(walks, 250);
  EXPECT_EQ(p.draw(both, 9), p.draw(both, 9));
  EXPECT_NE(p.draw(both, 9), p.draw(both, 10));
  EXPECT_THROW_MSG(p.draw_classes(3, {"unused"}, 1),
                   "'unused' is not a class of the model's training clips (walk, wave)");
}

TEST(LatentPrior, JsonRoundTripIsExact) {
  for (const char* cov : {"diag", "full"}) {
    const LatentPrior p = two_class_prior(cov);
    const LatentPrior q = LatentPrior::from_json(nlohmann::json::parse(p.to_json().dump()), 4, "m");
    const auto classes = p.draw_classes(20, {}, 3);
    EXPECT_EQ(p.draw(classes, 3), q.draw(classes, 3)) << cov;
    const double z[4] = {0.3, -1, 2, 0};
    EXPECT_EQ(p.log_density(z), q.log_density(z)) << cov;
  }
  const LatentPrior p = two_class_prior("diag");
  EXPECT_THROW_MSG(LatentPrior::from_json(p.to_json(), 8, "model 'm'"),
                   "model 'm': fitted to latents of 4 dimensions, the model has 8");
  auto j = p.to_json();
  j["classes"][0]["mixture"]["components"][0]["std"][1] = -1;
  EXPECT_THROW_MSG(LatentPrior::from_json(j, 4, "m"),
                   "m class 0 (walk) component 0: 'std' must be positive");
}

TEST(LatentPrior, ModelFileKeepsThePriorAndMixtureNeedsOne) {
  test::TempDir dir;
  ModelConfig c;
  c.latent = 4;
  c.channels = {4, 4, 4};
  c.final_channels = 4;
  Model m(c);
  const std::string bare = (dir.path / "bare.pt").string(), with = (dir.path / "with.pt").string();
  m.save(bare, false);
  EXPECT_THROW_MSG(draw_latents(Model::load(bare), "mixture", 3, 1),
                   "sampling 'mixture' needs the mixture prior, and this model has none: fit it "
                   "with `natlab prior fit MODEL --dataset D` (natlab train fits it at its end)");
  m.set_latent_prior(two_class_prior("full"));
  m.save(with, false);
  const Model loaded = Model::load(with);
  ASSERT_NE(loaded.latent_prior(), nullptr);
  EXPECT_EQ(draw_latents(loaded, "mixture", 30, 4, nullptr, {"wave"}),
            draw_latents(m, "mixture", 30, 4, nullptr, {"wave"}));
  EXPECT_EQ(draw_mixture_latents(loaded, {"walk", "wave"}, 2), m.latent_prior()->draw({0, 1}, 2));
  EXPECT_THROW_MSG(draw_latents(loaded, "prior", 3, 1, nullptr, {"walk"}),
                   "drawing from chosen classes needs sampling 'mixture', not 'prior'");
}

TEST(LatentPrior, MatchingClassMixKeepsTheProportions) {
  EXPECT_EQ(matching_class_mix({"walk", "bow", "walk", "run"}, 4),
            (std::vector<std::string>{"walk", "walk", "bow", "run"}));
  const auto mix = matching_class_mix({"walk", "walk", "bow"}, 10);
  EXPECT_EQ(std::count(mix.begin(), mix.end(), "walk"), 7);
  EXPECT_EQ(std::count(mix.begin(), mix.end(), "bow"), 3);
}

TEST(LatentPrior, ProtocolGenKeysAreChecked) {
  Protocol p = parse_protocol(
      "[stimuli.gen]\nsampling = \"mixture\"\nclasses = [\"walk\", \"bow\"]\n", "s.toml");
  EXPECT_EQ(p.stimuli.gen_classes, (std::vector<std::string>{"walk", "bow"}));
  p = parse_protocol("[stimuli.gen]\nsampling = \"mixture\"\nmatch = \"orig\"\n", "s.toml");
  EXPECT_EQ(p.stimuli.gen_match, "orig");
  EXPECT_THROW_MSG(parse_protocol("[stimuli.gen]\nclasses = [\"walk\"]\n", "s.toml"),
                   "s.toml:2: stimuli.gen.classes: needs sampling = \"mixture\" (the model's "
                   "mixture prior), not \"prior\"");
  EXPECT_THROW_MSG(
      parse_protocol("[stimuli.gen]\nsampling = \"mixture\"\nmatch = \"test\"\n", "s.toml"),
      "s.toml:3: stimuli.gen.match: must be one of none, orig, not 'test'");
  EXPECT_THROW_MSG(
      parse_protocol("[stimuli.gen]\nsampling = \"mixture\"\nclasses = \"walk\"\n", "s.toml"),
      "s.toml:3: stimuli.gen.classes: expected an array of strings");
  EXPECT_THROW_MSG(
      parse_protocol("[stimuli.gen]\nsampling = \"mixture\"\nclass = [\"walk\"]\n", "s.toml"),
      "s.toml:3: stimuli.gen.class: unknown key (did you mean 'classes'?)");
  EXPECT_THROW_MSG(
      parse_protocol(
          "[stimuli.gen]\nsampling = \"mixture\"\nclasses = [\"walk\"]\nmatch = \"orig\"\n",
          "s.toml"),
      "s.toml:4: stimuli.gen.match: give classes or match = \"orig\", not both");
}

TEST(LatentPrior, GenClassesAreCheckedAgainstTheDatasetWithFileAndLine) {
  Dataset ds = build_dataset({test::fixture("bvh/bandai-namco")}, {});
  ModelConfig c;
  c.latent = 4;
  c.channels = {4, 4, 4};
  c.final_channels = 4;
  Model m(c);
  m.set_normalisation(ds);
  Protocol p = parse_protocol(
      "[stimuli.gen]\ncount = 2\nsampling = \"mixture\"\nclasses = [\"flying\"]\n"
      "[stimuli.orig]\ncount = 0\n[stimuli.bln]\ncount = 0\n",
      "study.toml");
  const std::string e = test::thrown_message([&] {
    build_stimulus_set(p, {&ds, "d", &m, "m"}, 1);
  });
  EXPECT_TRUE(e.starts_with(
      "study.toml:4: stimuli.gen.classes: the dataset has no class 'flying' (it has "))
      << e;
  p = parse_protocol(
      "[stimuli.gen]\ncount = 2\nsampling = \"mixture\"\nmatch = \"orig\"\n"
      "[stimuli.orig]\ncount = 0\n[stimuli.bln]\ncount = 0\n",
      "study.toml");
  EXPECT_THROW_MSG(build_stimulus_set(p, {&ds, "d", &m, "m"}, 1),
                   "study.toml:4: stimuli.gen.match: match = \"orig\" needs Orig stimuli, the "
                   "protocol asks for none");
}

}  // namespace
}  // namespace natlab
