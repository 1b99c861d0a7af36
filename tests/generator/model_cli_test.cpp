// natlab train / sample / encode / interpolate / evaluate from the command line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "core/npy.hpp"
#include "generator/model.hpp"
#include "motion/motion_io.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string repo_dataset() {
  return (std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path() / "data" / "bandai-namco.npz").string();
}

// A tiny dataset file of real clips and a tiny model trained on it for one epoch, shared by the tests.
class ModelCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    Dataset full = load_dataset(repo_dataset());
    Dataset ds = full;
    ds.clips.clear(), ds.labels.clear(), ds.is_test.clear(), ds.origins.clear(), ds.provenance.clear();
    for (bool test : {false, true}) {
      auto idx = full.indices(test);
      for (int k = 0; k < (test ? 3 : 6); ++k) {
        int i = idx[static_cast<std::size_t>(k * 13) % idx.size()];
        ds.clips.insert(ds.clips.end(), full.clip(i), full.clip(i) + full.clip_floats());
        ds.labels.push_back(full.labels[static_cast<std::size_t>(i)]);
        ds.is_test.push_back(test);
        ds.origins.insert(ds.origins.end(), &full.origins[static_cast<std::size_t>(i) * 3],
                          &full.origins[static_cast<std::size_t>(i) * 3] + 3);
        ds.provenance.push_back(full.provenance[static_cast<std::size_t>(i)]);
      }
    }
    save_dataset(*dir_ / "small.npz", ds, false);
    auto r = test::run_natlab("train --dataset " + *dir_ / "small.npz" + " --out " + *dir_ / "m.pt" +
                              " --epochs 1 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& name) { return *dir_ / name; }
  static test::TempDir* dir_;
};
test::TempDir* ModelCli::dir_ = nullptr;

TEST_F(ModelCli, HelpListsTheOptions) {
  auto r = test::run_natlab("train --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt : {"--dataset", "--out", "--epochs", "--seed", "--resume"})
    EXPECT_NE(r.output.find(opt), std::string::npos) << opt;
  r = test::run_natlab("sample --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--n"), std::string::npos);
  for (const char* cmd : {"encode", "interpolate", "evaluate"}) EXPECT_EQ(test::run_natlab(std::string(cmd) + " --help").exit_code, 0);
}

TEST_F(ModelCli, TrainWritesModelCheckpointAndLog) {
  EXPECT_TRUE(std::filesystem::exists(path("m.pt")));
  EXPECT_TRUE(std::filesystem::exists(path("m.last.pt")));
  std::ifstream log(path("m.log.csv"));
  std::string header;
  std::getline(log, header);
  EXPECT_EQ(header.rfind("epoch,alpha,train_loss", 0), 0u) << header;
}

TEST_F(ModelCli, SampleIsReproducibleAndSavesLatents) {
  auto a = test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 4 --out " + path("sa"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  auto b = test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 4 --out " + path("sb"));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto c = test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 5 --out " + path("sc"));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  for (const char* f : {"sample-000.npy", "sample-001.npy", "sample-002.npy", "latents.npy"})
    EXPECT_EQ(slurp(path("sa") + "/" + f), slurp(path("sb") + "/" + f)) << f;
  EXPECT_NE(slurp(path("sa") + "/latents.npy"), slurp(path("sc") + "/latents.npy"));
  Motion m = load_motion_npy(path("sa") + "/sample-001.npy");
  EXPECT_EQ(m.frames, 240);
  EXPECT_EQ(m.joints, 21);
  auto z = npy::load(path("sa") + "/latents.npy");
  EXPECT_EQ(z.shape, (std::vector<std::int64_t>{3, 8}));
  auto manifest = nlohmann::json::parse(slurp(path("sa") + "/manifest.json"));
  EXPECT_EQ(manifest["seed"], 4);
  EXPECT_EQ(manifest["files"].size(), 3u);
}

TEST_F(ModelCli, EvaluatePrintsJson) {
  auto r = test::run_natlab("evaluate --model " + path("m.pt") + " --dataset " + path("small.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["test_clips"], 3);
  EXPECT_TRUE(j.contains("recon_mm"));
  EXPECT_TRUE(j.contains("knn_accuracy"));
  EXPECT_TRUE(j.contains("chance_majority"));
  EXPECT_EQ(j["dataset_matches_training"], true);
}

TEST_F(ModelCli, EncodeAndInterpolate) {
  auto r = test::run_natlab("encode --model " + path("m.pt") + " --dataset " + path("small.npz") + " --out " +
                            path("codes.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(path("codes.npz")));
  r = test::run_natlab("interpolate --model " + path("m.pt") + " --dataset " + path("small.npz") +
                       " --a 0 --b 7 --steps 4 --out " + path("blend"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(path("blend") + "/step-003.npy"));
  auto z = npy::to_f32(npy::load(path("blend") + "/latents.npy"), "latents");
  ASSERT_EQ(z.size(), 4u * 8u);
  for (int k = 0; k < 8; ++k)  // the midpoints lie on the segment between the ends
    EXPECT_NEAR(z[static_cast<std::size_t>(8 + k)], (2 * z[static_cast<std::size_t>(k)] + z[static_cast<std::size_t>(24 + k)]) / 3, 1e-5);
  r = test::run_natlab("interpolate --model " + path("m.pt") + " --dataset " + path("small.npz") +
                       " --a 0 --b 99 --out " + path("blend2"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
}

TEST_F(ModelCli, Errors) {
  auto r = test::run_natlab("sample --model " + path("missing.pt") + " --out " + path("x"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot open model"), std::string::npos) << r.output;
  r = test::run_natlab("sample --model " + path("m.pt"));
  EXPECT_NE(r.exit_code, 0);  // --out is required
  r = test::run_natlab("train --dataset " + path("small.npz") + " --out " + path("no/such/dir/m.pt") + " --epochs 1 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot write model"), std::string::npos) << r.output;
  r = test::run_natlab("train --out " + path("z.pt") + " --resume " + path("m.pt") + " --dataset " + repo_dataset() + " --epochs 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("different dataset"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace natlab
