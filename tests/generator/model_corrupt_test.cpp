// A model file is checked before use. A tensor whose storage is shorter than
// its shape (sample used to segfault, evaluate to read out of bounds), weights that do not fit
// the config, non-finite weights or statistics, and meta of the wrong type are natlab::Errors that
// name the file and what is wrong; training settings out of range and a loss that becomes
// non-finite stop `train` with a clear message.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <cmath>
#include <filesystem>

#include "core/error.hpp"
#include "generator/model.hpp"
#include "test_support.hpp"
#include "zip_edit.hpp"

namespace natlab {
namespace {

ModelConfig tiny() {
  ModelConfig c;
  c.latent = 8;
  c.channels = {6, 8, 10};
  c.final_channels = 6;
  return c;
}

std::string saved_tiny(const test::TempDir& dir, const std::string& name) {
  Model m(tiny(), 3);
  m.save(dir / name);
  return dir / name;
}

// Rewrites the meta JSON of a model file.
void edit_meta(const std::string& path, const std::function<void(nlohmann::json&)>& edit) {
  auto members = test::read_zip(path);
  for (auto& m : members)
    if (m.name.ends_with("/data.pkl")) {
      auto [at, len] = test::find_pickled_json(m.data, "{\"config\":");
      auto meta = nlohmann::json::parse(m.data.substr(at, len));
      edit(meta);
      test::replace_pickled_json(m.data, at, len, meta.dump());
    }
  test::write_zip(path, members);
}

std::string load_error(const std::string& path) {
  return test::thrown_message([&] { Model::load(path); });
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

TEST(CorruptModel, TheZipRewriterKeepsAModelLoadable) {
  test::TempDir dir;
  const std::string p = saved_tiny(dir, "m.pt");
  edit_meta(p, [](nlohmann::json&) {});
  Model m = Model::load(p);
  EXPECT_EQ(m.config().latent, 8);
}

TEST(CorruptModel, StorageShorterThanItsShapeIsAnErrorNotACrash) {
  test::TempDir dir;
  const std::string p = saved_tiny(dir, "short.pt");
  auto members = test::read_zip(p);
  auto& record = test::largest_data_member(members);
  record.data.resize(record.data.size() / 4);
  test::write_zip(p, members);
  const std::string e = load_error(p);
  EXPECT_TRUE(e.starts_with("model '" + p + "': corrupt file: a tensor storage of ")) << e;
  EXPECT_TRUE(contains(e, "bytes has fewer bytes of data in the file (record data/")) << e;
  EXPECT_TRUE(e.ends_with(" bytes): a truncated record")) << e;
  // `natlab sample` used to die with SIGSEGV (rc 139) here.
  auto r = test::run_natlab("sample --model " + p + " --n 1 --out " + (dir / "samples"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_TRUE(contains(r.output, "natlab: error: model '" + p + "': corrupt file")) << r.output;
}

TEST(CorruptModel, NonFiniteWeightNamesTheTensor) {
  test::TempDir dir;
  const std::string p = saved_tiny(dir, "nan.pt");
  auto members = test::read_zip(p);
  auto& record = test::largest_data_member(members);  // out.weight, float32
  const float nan = std::nanf("");
  std::memcpy(record.data.data() + 4 * 7, &nan, 4);
  test::write_zip(p, members);
  const std::string e = load_error(p);
  EXPECT_TRUE(e.starts_with(
      "model '" + p + "': tensor 'model/out/weight' holds the non-finite value nan at [0, 0, 7]"))
      << e;
}

TEST(CorruptModel, ConfigThatDoesNotFitTheWeightsIsAnError) {
  test::TempDir dir;
  std::string p = saved_tiny(dir, "latent.pt");
  edit_meta(p, [](nlohmann::json& m) { m["config"]["latent"] = 6; });
  std::string e = load_error(p);
  EXPECT_TRUE(e.starts_with("model '" + p + "': tensor '")) << e;
  EXPECT_TRUE(contains(e, "latent 6")) << e;
  EXPECT_TRUE(contains(e, "the config does not match the weights")) << e;

  p = saved_tiny(dir, "window.pt");
  edit_meta(p, [](nlohmann::json& m) { m["config"]["window"] = 120; });
  e = load_error(p);
  EXPECT_TRUE(contains(e, "window 120")) << e;
  EXPECT_TRUE(contains(e, "the config does not match the weights")) << e;

  p = saved_tiny(dir, "nokeys.pt");
  edit_meta(p, [](nlohmann::json& m) { m["config"] = nlohmann::json::object(); });
  EXPECT_EQ(load_error(p), "model '" + p + "': bad model config: 'window' is missing");
  edit_meta(p, [](nlohmann::json& m) { m.erase("config"); });
  EXPECT_EQ(load_error(p), "model '" + p + "': meta: 'config' is missing");
  p = saved_tiny(dir, "type.pt");
  edit_meta(p, [](nlohmann::json& m) { m["config"]["latent"] = "eight"; });
  EXPECT_EQ(load_error(p),
            "model '" + p + "': bad model config: 'latent' must be an integer, got \"eight\"");
  edit_meta(p, [](nlohmann::json& m) { m["config"]["latent"] = 100000000; });
  EXPECT_EQ(load_error(p),
            "model '" + p + "': model latent size must be 1 to 10000, got 100000000");
}

TEST(CorruptModel, MetaOfTheWrongTypeIsAnErrorNamingTheKey) {
  test::TempDir dir;
  std::string p = saved_tiny(dir, "array.pt");
  edit_meta(p, [](nlohmann::json& m) { m = nlohmann::json::array({m}); });
  // The JSON text no longer starts with {"config": but the loader sees an array.
  EXPECT_EQ(load_error(p), "model '" + p + "': meta: expected an object, got array");

  p = saved_tiny(dir, "mean.pt");
  edit_meta(p, [](nlohmann::json& m) { m["mean"][5] = 1e40; });  // beyond float: inf
  EXPECT_EQ(load_error(p), "model '" + p + "': meta 'mean' (channel): non-finite value inf at [5]");
  edit_meta(p, [](nlohmann::json& m) {
    m["mean"][5] = 0;
    m["std"][2] = -1;
  });
  EXPECT_EQ(load_error(p), "model '" + p + "': meta 'std' (channel): negative value at [2]");
  edit_meta(p, [](nlohmann::json& m) {
    m["std"][2] = 1;
    m["info"]["epoch"] = "seven";
  });
  EXPECT_EQ(load_error(p),
            "model '" + p + "': meta: info 'epoch' must be an integer, got \"seven\"");
  edit_meta(p, [](nlohmann::json& m) {
    m["info"] = nlohmann::json::object();
    m["fps"] = "60";
  });
  EXPECT_EQ(load_error(p), "model '" + p + "': meta: 'fps' must be a number, got \"60\"");
  edit_meta(p, [](nlohmann::json& m) {
    m["fps"] = 60;
    m["version"] = "1";
  });
  EXPECT_EQ(load_error(p), "model '" + p + "': unsupported version \"1\"");
}

TEST(CorruptModel, FolderAndFifoAreErrors) {
  test::TempDir dir;
  std::filesystem::create_directory(dir / "m.pt");
  EXPECT_EQ(load_error(dir / "m.pt"),
            "cannot open model '" + (dir / "m.pt") + "': it is a folder, not a model file");
  ASSERT_EQ(mkfifo((dir / "f.pt").c_str(), 0600), 0);
  EXPECT_EQ(load_error(dir / "f.pt"),
            "cannot open model '" + (dir / "f.pt") + "': not a regular file");
}

TEST(CorruptModel, SkeletonMismatchSaysWhatDiffers) {
  Model m(tiny());
  Dataset ok;
  ok.mean.assign(66, 0.f);
  ok.std.assign(66, 1.f);
  Dataset renamed = ok;
  renamed.skeleton.names[3] = "LeftAnkle";
  EXPECT_THROW_MSG(m.check_compatible(renamed),
                   "model skeleton differs from the dataset's: joint 3 is 'LeftFoot' in the model, "
                   "'LeftAnkle' in the dataset");
  Dataset reordered = ok;
  std::swap(reordered.skeleton.names[1], reordered.skeleton.names[5]);
  EXPECT_THROW_MSG(m.check_compatible(reordered),
                   "model skeleton differs from the dataset's: the same joints in another order "
                   "(joint 1 is 'LeftUpLeg' "
                   "in the model, 'RightUpLeg' in the dataset)");
  Dataset reparented = ok;
  reparented.skeleton.parents[4] = 2;
  EXPECT_THROW_MSG(m.check_compatible(reparented),
                   "model skeleton differs from the dataset's: the parent of 'LeftToeBase' is "
                   "'LeftFoot' in the model, "
                   "'LeftLeg' in the dataset");
  Dataset fewer = ok;
  fewer.skeleton.names.pop_back();
  fewer.skeleton.parents.pop_back();
  EXPECT_THROW_MSG(
      m.check_compatible(fewer),
      "model skeleton differs from the dataset's: the model has 21 joints, the dataset 20");
}

TEST(CorruptModel, TrainingSettingsOutOfRangeAreErrors) {
  TrainConfig t;
  EXPECT_NO_THROW(t.validate());
  t.learning_rate = -1;
  EXPECT_THROW_MSG(t.validate(),
                   "train: learning rate must be a positive number (at most 10), got -1");
  t.learning_rate = std::nan("");
  EXPECT_THROW_MSG(t.validate(),
                   "train: learning rate must be a positive number (at most 10), got nan");
  t = TrainConfig{};
  t.weight_decay = INFINITY;
  EXPECT_THROW_MSG(t.validate(), "train: weight decay must be >= 0, got inf");
  t = TrainConfig{};
  t.alpha.alpha_max = std::nan("");
  EXPECT_THROW_MSG(t.validate(), "train: alpha max must be >= 0, got nan");
  t = TrainConfig{};
  t.alpha.warmup = -3;
  EXPECT_THROW_MSG(t.validate(), "train: warm-up epochs must be >= 0, got -3");
  // train() checks them before it builds anything.
  test::TempDir dir;
  Dataset ds;
  t = TrainConfig{};
  t.learning_rate = -1;
  EXPECT_THROW_MSG(train(ds, tiny(), t, dir / "m.pt"),
                   "train: learning rate must be a positive number (at most 10), got -1");
}

namespace {

// Six synthetic clips, four for training.
Dataset synthetic_dataset() {
  Dataset ds;
  const int n = 6;
  ds.clips.assign(static_cast<std::size_t>(n) * ds.clip_floats(), 0.1f);
  for (std::size_t i = 0; i < ds.clips.size(); i += 7)
    ds.clips[i] = static_cast<float>(i % 13) * 0.01f;
  ds.labels.assign(n, 0);
  ds.label_names = {"walk"};
  ds.is_test = {0, 0, 0, 0, 1, 1};
  ds.origins.assign(3 * n, 0.0f);
  ds.sources = {"a.bvh"};
  for (int i = 0; i < n; ++i) ds.provenance.push_back({0, 120 * i, 120 * i + 240, false});
  ds.mean.assign(66, 0.0f);
  ds.std.assign(66, 1.0f);
  return ds;
}

}  // namespace

TEST(CorruptModel, TrainStopsWhenTheLossBecomesNonFinite) {
  // Finite but huge values (as an in-memory dataset may hold: load_dataset refuses them) square to
  // inf in the loss; train must stop instead of writing a NaN model.
  Dataset ds = synthetic_dataset();
  ds.clips[1000] = 1e30f;
  test::TempDir dir;
  TrainConfig t;
  t.epochs = 2;
  t.batch = 4;
  t.augment = t.mirror = false;
  const std::string e = test::thrown_message([&] { train(ds, tiny(), t, dir / "m.pt"); });
  EXPECT_TRUE(e.starts_with("train: the loss became inf in epoch 1, batch 1 of 1") ||
              e.starts_with("train: the loss became nan in epoch 1, batch 1 of 1"))
      << e;
  EXPECT_TRUE(contains(e, "training stopped, nothing was written")) << e;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.pt"));
}

TEST(CorruptModel, ResumeFromAPointOutsideTheRunIsAnError) {
  Dataset ds = synthetic_dataset();
  test::TempDir dir;
  TrainConfig t;
  t.epochs = 1;
  t.batch = 4;
  t.augment = t.mirror = false;
  train(ds, tiny(), t, dir / "m.pt");
  const std::string last = last_path(dir / "m.pt");
  edit_meta(last, [](nlohmann::json& m) { m["info"]["batch"] = 999; });
  t.epochs = 2;
  EXPECT_THROW_MSG(train(ds, tiny(), t, dir / "m.pt", last),
                   "cannot resume from '" + last +
                       "': it stopped at epoch 1, batch 999, which is not a point of this run (1 "
                       "batches per epoch)");
}

}  // namespace natlab
