// The DGHMM: shapes, loss, files, mismatches, sampling, and short real training runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.hpp"
#include "generator/model.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

ModelConfig tiny_config(int window = 240, int dims = 66) {
  ModelConfig c;
  c.window = window;
  c.dims = dims;
  c.latent = 8;
  c.channels = {6, 8, 10};
  c.final_channels = 6;
  c.upsample = "transposed";  // the thesis's network: the training mechanics are the same for both
  c.velocity_weight = 0;
  return c;
}

std::vector<float> random_values(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> d;
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

std::string repo_dataset() {
  return (std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path() / "data" /
          "bandai-namco.npz")
      .string();
}

// A few real clips of the shipped dataset: `train` training and `test` test clips.
Dataset small_real_dataset(int train, int test) {
  Dataset full = load_dataset(repo_dataset());
  Dataset ds = full;
  ds.clips.clear(), ds.labels.clear(), ds.is_test.clear(), ds.origins.clear(),
      ds.provenance.clear();
  auto take = [&](const std::vector<int>& idx, int count) {
    for (int k = 0; k < count && k < static_cast<int>(idx.size()); ++k) {
      // Spread over the whole split, so the subset is as varied as the data its statistics are of.
      int i = idx[static_cast<std::size_t>(k) * idx.size() / static_cast<std::size_t>(count)];
      ds.clips.insert(ds.clips.end(), full.clip(i), full.clip(i) + full.clip_floats());
      ds.labels.push_back(full.labels[static_cast<std::size_t>(i)]);
      ds.is_test.push_back(full.is_test[static_cast<std::size_t>(i)]);
      ds.origins.insert(ds.origins.end(), &full.origins[static_cast<std::size_t>(i) * 3],
                        &full.origins[static_cast<std::size_t>(i) * 3] + 3);
      ds.provenance.push_back(full.provenance[static_cast<std::size_t>(i)]);
    }
  };
  take(full.indices(false), train);
  take(full.indices(true), test);
  return ds;  // keeps the full training mean/std, as a real subset would
}

TEST(ModelTest, ShapesThroughTheNetwork) {
  for (auto [window, dims] : {std::pair{240, 66}, std::pair{48, 6}}) {
    Model m(tiny_config(window, dims));
    EXPECT_GT(m.parameter_count(), 0);
    const int n = 3;
    auto x = random_values(static_cast<std::size_t>(n * window * dims), 1);
    std::vector<float> mu, lv;
    m.encode(x, n, mu, lv);
    EXPECT_EQ(mu.size(), static_cast<std::size_t>(n * 8));
    EXPECT_EQ(lv.size(), static_cast<std::size_t>(n * 8));
    auto y = m.decode(mu, n);
    EXPECT_EQ(y.size(), x.size());
  }
  EXPECT_THROW(Model(tiny_config(100, 66)), Error);  // 100 is not a multiple of 8
  Model m(tiny_config());
  std::vector<float> mu, lv;
  EXPECT_THROW(m.encode(std::vector<float>(10), 1, mu, lv), Error);
  EXPECT_THROW(m.decode(std::vector<float>(7), 1), Error);
}

TEST(ModelTest, DefaultArchitectureParameterCount) {
  // 32/48/64 channels, final 32, latent 100, T 240, D 66: the counts docs/model.md states, for
  // the thesis's decoder (transposed convolutions) and the default one (linear up-sampling).
  ModelConfig thesis;
  thesis.upsample = "transposed";
  EXPECT_EQ(Model(thesis).parameter_count(), 681290);
  EXPECT_EQ(Model().parameter_count(), 681290 - 64 * 48 - 48 * 32 - 32 * 32);
}

TEST(ModelTest, LossOnAHandCheckedCase) {
  // One clip: x = (1, 2), x̂ = (0, 0) → recon = 1 + 4 = 5.
  // μ = (1, 0), log σ² = (0, log 2): KL = ½(μ² + σ² − 1 − log σ²) summed
  //   = ½(1 + 1 − 1 − 0) + ½(0 + 2 − 1 − log 2) = 0.5 + 0.5 − ½ log 2.
  const double kl = 1.0 - 0.5 * std::log(2.0);
  auto t = vae_loss({1, 2}, {0, 0}, {1, 0}, {0, static_cast<float>(std::log(2.0))}, 1, 0.5);
  EXPECT_NEAR(t.recon, 5.0, 1e-9);
  EXPECT_NEAR(t.kl, kl, 1e-6);
  EXPECT_NEAR(t.total, 5.0 + 0.5 * kl, 1e-6);
  // Two clips: terms are averaged over the batch.
  auto t2 = vae_loss({1, 2, 3, 0}, {0, 0, 0, 0}, {1, 0}, {0, 0}, 2, 1.0);
  EXPECT_NEAR(t2.recon, (5.0 + 9.0) / 2, 1e-9);
  EXPECT_NEAR(t2.kl, 0.25, 1e-9);
  EXPECT_NEAR(t2.total, 7.25, 1e-9);
  EXPECT_THROW(vae_loss({1}, {1, 2}, {0}, {0}, 1, 1.0), Error);
}

TEST(ModelTest, VelocityLossPenalisesJitterNotOffsets) {
  // One clip of 4 frames × 1 channel. x = 0; x̂ = (1, 1, 1, 1) is a constant offset: recon 4,
  // velocity 0. x̂ = (1, −1, 1, −1) jitters: recon 4 too, but Δx̂ = (−2, 2, −2) → velocity 12.
  auto offset = vae_loss({0, 0, 0, 0}, {1, 1, 1, 1}, {0}, {0}, 1, 1.0, 4, 0.5);
  auto jitter = vae_loss({0, 0, 0, 0}, {1, -1, 1, -1}, {0}, {0}, 1, 1.0, 4, 0.5);
  EXPECT_NEAR(offset.recon, 4.0, 1e-12);
  EXPECT_NEAR(jitter.recon, 4.0, 1e-12);
  EXPECT_NEAR(offset.velocity, 0.0, 1e-12);
  EXPECT_NEAR(jitter.velocity, 12.0, 1e-12);
  EXPECT_NEAR(jitter.total, 4.0 + 0.5 * 12.0, 1e-12);
  // Weight 0 is the thesis's loss: the velocity term is left out of the total.
  EXPECT_NEAR(vae_loss({0, 0, 0, 0}, {1, -1, 1, -1}, {0}, {0}, 1, 1.0, 4, 0.0).total, 4.0, 1e-12);
}

TEST(ModelTest, LinearUpsamplingDecoderAndOldConfigs) {
  ModelConfig linear;  // the default
  Model m(linear);
  // k3 convolutions instead of k4 transposed ones: 48·64·(3−4) + 32·48·(3−4) + 32·32·(3−4) weights fewer.
  EXPECT_EQ(m.parameter_count(), 681290 - 64 * 48 - 48 * 32 - 32 * 32);
  auto back = ModelConfig::from_json(linear.to_json());
  EXPECT_EQ(back.upsample, "linear");
  // A config written before the option existed is the thesis's network and loss.
  auto old = ModelConfig{}.to_json();
  old.erase("upsample");
  old.erase("velocity_weight");
  EXPECT_EQ(ModelConfig::from_json(old).upsample, "transposed");
  EXPECT_EQ(ModelConfig::from_json(old).velocity_weight, 0.0);
  linear.upsample = "nearest";
  EXPECT_EQ(test::thrown_message([&] { linear.validate(); }),
            "model upsample must be \"transposed\" or \"linear\", got \"nearest\"");
}

TEST(ModelTest, AlphaSchedule) {
  AlphaSchedule a{2, 4, 1.0};
  EXPECT_EQ(a.at(0), 0.0);
  EXPECT_EQ(a.at(1.9), 0.0);
  EXPECT_DOUBLE_EQ(a.at(4), 0.5);
  EXPECT_DOUBLE_EQ(a.at(6), 1.0);
  EXPECT_DOUBLE_EQ(a.at(100), 1.0);
  EXPECT_FALSE(a.annealed(5));
  EXPECT_TRUE(a.annealed(6));
}

TEST(ModelTest, SaveLoadGivesIdenticalOutputs) {
  test::TempDir dir;
  Model m(tiny_config(), 3);
  Dataset ds;
  ds.mean = random_values(66, 2);
  ds.std.assign(66, 0.5f);
  ds.clips.assign(ds.clip_floats(), 0.0f);
  ds.labels = {0};
  ds.is_test = {0};
  m.set_normalisation(ds);
  m.save(dir / "m.pt");
  Model l = Model::load(dir / "m.pt");
  EXPECT_EQ(l.config().to_json(), m.config().to_json());
  EXPECT_EQ(l.mean(), m.mean());
  EXPECT_EQ(l.std(), m.std());
  EXPECT_EQ(l.skeleton().names, m.skeleton().names);
  EXPECT_EQ(l.info().at("dataset_fingerprint"), ds.fingerprint());
  auto x = random_values(2 * 240 * 66, 4);
  std::vector<float> mu1, lv1, mu2, lv2;
  m.encode(x, 2, mu1, lv1);
  l.encode(x, 2, mu2, lv2);
  EXPECT_EQ(mu1, mu2);
  EXPECT_EQ(lv1, lv2);
  EXPECT_EQ(m.decode(mu1, 2), l.decode(mu1, 2));
  EXPECT_FALSE(std::filesystem::exists(dir / "m.pt.tmp"));
}

TEST(ModelTest, LoadErrors) {
  test::TempDir dir;
  try {
    Model::load(dir / "missing.pt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open model"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "junk.pt") << "not a model";
  EXPECT_THROW(Model::load(dir / "junk.pt"), Error);
}

TEST(ModelTest, MismatchedDatasetIsAClearError) {
  Model m(tiny_config());
  auto expect_error = [&](const Dataset& ds, const std::string& text) {
    try {
      m.check_compatible(ds);
      FAIL() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  Dataset ok;
  ok.mean.assign(66, 0.f);
  ok.std.assign(66, 1.f);
  EXPECT_NO_THROW(m.check_compatible(ok));
  Dataset t = ok;
  t.window = 120;
  expect_error(t, "240 frames, dataset has 120");
  Dataset d = ok;
  d.dims = 69;
  expect_error(d, "66 channels per frame, dataset has 69");
  Dataset s = ok;
  s.skeleton.names[3] = "LeftAnkle";
  expect_error(s, "skeleton");
  Dataset n = ok;
  n.mean.clear();
  expect_error(n, "normalisation");
}

TEST(ModelTest, SeededSamplingIsReproducible) {
  Model m(tiny_config(), 5);
  auto a = m.sample_latents(4, 7), b = m.sample_latents(4, 7), c = m.sample_latents(4, 8);
  EXPECT_EQ(a.size(), 4u * 8u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_EQ(m.decode(a, 4), m.decode(b, 4));
}

TrainConfig tiny_train(int epochs) {
  TrainConfig t;
  t.epochs = epochs;
  t.batch = 8;
  t.learning_rate = 3e-3;
  t.alpha = {0, 3, 1.0};
  t.seed = 11;
  return t;
}

std::vector<std::vector<double>> read_log(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> r;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) r.push_back(std::stod(cell));
    rows.push_back(r);
  }
  return rows;
}

TEST(ModelTraining, ShortRealRunLowersTheLoss) {
  Dataset ds = small_real_dataset(12, 4);
  test::TempDir dir;
  std::string out = dir / "m.pt";
  int epochs_seen = 0;
  TrainCallbacks cb;
  cb.on_epoch = [&](const EpochStats&) { ++epochs_seen; };
  auto r = train(ds, tiny_config(), tiny_train(8), out, {}, cb);
  EXPECT_EQ(r.epochs_done, 8);
  EXPECT_EQ(epochs_seen, 8);
  EXPECT_FALSE(r.interrupted);
  auto rows = read_log(log_path(out));
  ASSERT_EQ(rows.size(), 8u);
  EXPECT_LT(rows.back()[3], 0.85 * rows.front()[3]);  // train recon (12 varied real clips: slow)
  EXPECT_LT(rows.back()[2], rows.front()[2]);         // train loss
  EXPECT_TRUE(std::isfinite(rows.back()[5]));  // test recon (4 clips: too few to expect a drop)
  Model m = Model::load(out);
  EXPECT_EQ(m.info().at("dataset_fingerprint"), ds.fingerprint());
  EXPECT_TRUE(std::filesystem::exists(last_path(out)));
  // The default decoder (linear up-sampling, velocity loss) learns too.
  ModelConfig smooth = tiny_config();
  smooth.upsample = "linear";
  smooth.velocity_weight = 1;
  train(ds, smooth, tiny_train(8), dir / "smooth.pt");
  auto smooth_rows = read_log(log_path(dir / "smooth.pt"));
  EXPECT_LT(smooth_rows.back()[2], 0.85 * smooth_rows.front()[2]);  // train loss
  auto ev = evaluate(m, ds, 1);
  EXPECT_EQ(ev.test_clips, 4);
  EXPECT_EQ(ev.train_clips, 12);
  EXPECT_GT(ev.recon_mm, 0);
  // Per class: every test clip counted once, under its class's name, and the clip-weighted mean
  // of the classes is the overall error.
  int class_clips = 0;
  double weighted = 0;
  for (const auto& [name, e] : ev.recon_mm_by_class) {
    EXPECT_NE(std::find(ds.label_names.begin(), ds.label_names.end(), name), ds.label_names.end())
        << name;
    class_clips += e.clips;
    weighted += e.clips * e.recon_mm;
  }
  EXPECT_EQ(class_clips, ev.test_clips);
  EXPECT_NEAR(weighted / class_clips, ev.recon_mm, 1e-6 * ev.recon_mm);
  EXPECT_TRUE(ev.to_json().at("recon_mm_by_class").is_object());
  EXPECT_GE(ev.knn_accuracy, 0);
  EXPECT_LE(ev.knn_accuracy, 1);
}

TEST(ModelTraining, ResumeContinuesExactly) {
  Dataset ds = small_real_dataset(10, 3);
  test::TempDir dir;
  // Straight through: 3 epochs.
  train(ds, tiny_config(), tiny_train(3), dir / "a.pt");
  // Stopped after the first batch of epoch 1 and after epoch 2, resumed each time.
  std::atomic<bool> stop{false};
  TrainCallbacks cb;
  cb.stop = &stop;
  int batches_seen = 0;
  cb.on_batch = [&](int epoch, int, int, double, double) {
    if (epoch == 1 && ++batches_seen == 1) stop = true;
  };
  auto r1 = train(ds, tiny_config(), tiny_train(3), dir / "b.pt", {}, cb);
  EXPECT_TRUE(r1.interrupted);
  stop = false;
  batches_seen = 99;
  auto r2 = train(ds, tiny_config(), tiny_train(3), dir / "b.pt", last_path(dir / "b.pt"), cb);
  EXPECT_FALSE(r2.interrupted);
  EXPECT_EQ(r2.epochs_done, 3);

  Model a = Model::load(last_path(dir / "a.pt")), b = Model::load(last_path(dir / "b.pt"));
  auto z = a.sample_latents(3, 1);
  EXPECT_EQ(a.decode(z, 3), b.decode(z, 3));
  EXPECT_EQ(a.info().at("epoch"), 3);
  EXPECT_EQ(b.info().at("epoch"), 3);
  auto la = read_log(log_path(dir / "a.pt")), lb = read_log(log_path(dir / "b.pt"));
  ASSERT_EQ(la.size(), 3u);
  ASSERT_EQ(lb.size(), 3u);
  for (std::size_t e = 0; e < 3; ++e)
    for (std::size_t k = 0; k < 8; ++k)
      EXPECT_DOUBLE_EQ(la[e][k], lb[e][k]) << "epoch " << e << " column " << k;
}

TEST(ModelTraining, WarmStartBeginsFromTheTrainedWeights) {
  Dataset ds = small_real_dataset(10, 3);
  test::TempDir dir;
  train(ds, tiny_config(), tiny_train(4), dir / "a.pt");
  Model a = Model::load(dir / "a.pt");
  TrainConfig again = tiny_train(2);
  again.init_from = dir / "a.pt";
  again.learning_rate = 1e-4;  // a gentle second cycle
  ModelConfig other = tiny_config();
  other.latent = 5;  // ignored: the network is the file's
  train(ds, other, again, dir / "b.pt");
  Model b = Model::load(dir / "b.pt");
  EXPECT_EQ(b.config().latent, a.config().latent);
  EXPECT_EQ(b.info().at("epoch"), 2);  // its own count, from 0
  EXPECT_EQ(b.info().at("initialised_from").at("file"), dir / "a.pt");
  EXPECT_EQ(b.info().at("initialised_from").at("epoch"), a.info().at("epoch"));
  // Its first epoch starts where the first run ended, not from new weights.
  auto la = read_log(log_path(dir / "a.pt")), lb = read_log(log_path(dir / "b.pt"));
  ASSERT_EQ(lb.size(), 2u);
  EXPECT_LT(lb.front()[3], 0.9 * la.front()[3]);  // train recon
  // A warm start is a new run: it cannot also resume one.
  try {
    train(ds, tiny_config(), again, dir / "c.pt", last_path(dir / "a.pt"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--init"), std::string::npos) << e.what();
  }
}

TEST(ModelTraining, ResumeRejectsAnotherDataset) {
  Dataset ds = small_real_dataset(6, 2), other = small_real_dataset(8, 2);
  test::TempDir dir;
  train(ds, tiny_config(), tiny_train(1), dir / "m.pt");
  try {
    train(other, tiny_config(), tiny_train(2), dir / "n.pt", last_path(dir / "m.pt"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("different dataset"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace natlab
