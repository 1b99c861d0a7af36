// The mixture prior from the command line: train fits it, prior fit refits it, sample and
// evaluate draw from chosen classes, stimuli build matches the Orig set's class mix.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "generator/model.hpp"
#include "test_support.hpp"
#include "dataset_subset.hpp"

namespace natlab {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Two classes that look nothing alike (walking, raising both hands in place), 10 training and
// 3 test clips each, and a tiny model trained on them long enough to tell them apart.
class MixtureCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const Dataset full =
        load_dataset((std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path() / "data" /
                      "bandai-namco.npz")
                         .string());
    std::vector<int> picked;
    for (const char* name : {"walk", "raise-up-both-hands"}) {
      const int label =
          static_cast<int>(std::find(full.label_names.begin(), full.label_names.end(), name) -
                           full.label_names.begin());
      for (bool test : {false, true}) {
        int taken = 0;
        for (int i : full.indices(test)) {
          if (full.labels[static_cast<std::size_t>(i)] != label ||
              full.provenance[static_cast<std::size_t>(i)].padded)
            continue;
          picked.push_back(i);
          if (++taken == (test ? 3 : 10)) break;
        }
      }
    }
    const Dataset ds = test::dataset_subset(full, picked);
    save_dataset(*dir_ / "two.npz", ds, false);
    train_output_ = new std::string;
    auto r = test::run_natlab("train --dataset " + *dir_ / "two.npz" + " --out " + *dir_ / "m.pt" +
                              " --epochs 30 --batch 10 --ramp 5 --latent 8 --channels 8 8 8 "
                              "--final-channels 8 --threads 1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    *train_output_ = r.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete train_output_;
  }
  static std::string path(const std::string& name) { return *dir_ / name; }
  static std::string common() {
    return " --model " + path("m.pt") + " --dataset " + path("two.npz");
  }
  static test::TempDir* dir_;
  static std::string* train_output_;
};
test::TempDir* MixtureCli::dir_ = nullptr;
std::string* MixtureCli::train_output_ = nullptr;

TEST_F(MixtureCli, TrainFitsThePriorAndPriorFitRefitsIt) {
  EXPECT_NE(train_output_->find("fitted the mixture prior ("), std::string::npos) << *train_output_;
  ASSERT_NE(Model::load(path("m.pt")).latent_prior(), nullptr);
  auto r = test::run_natlab("prior fit " + path("m.pt") + " --dataset " + path("two.npz") +
                            " --out " + path("full.pt") + " --covariance full --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["covariance"], "full");
  EXPECT_EQ(j["classes"]["walk"]["clips"], 10);
  EXPECT_GE(j["classes"]["walk"]["components"].get<int>(), 1);
  EXPECT_TRUE(j["log_likelihood_per_clip"]["test"]["mixture"].is_number());
  EXPECT_EQ(Model::load(path("full.pt")).latent_prior()->covariance, "full");
  // Its own weights are untouched: the same prior draws decode to the same clips.
  EXPECT_EQ(Model::load(path("full.pt")).decode(std::vector<float>(8, 0.5f), 1),
            Model::load(path("m.pt")).decode(std::vector<float>(8, 0.5f), 1));
}

TEST_F(MixtureCli, SampleFromAClassIsReproducible) {
  for (const char* out : {"s1", "s2"}) {
    auto r =
        test::run_natlab("sample --model " + path("m.pt") +
                         " --sampling mixture --classes walk --n 4 --seed 3 --out " + path(out));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(slurp(path("s1") + "/latents.npy"), slurp(path("s2") + "/latents.npy"));
  EXPECT_EQ(slurp(path("s1") + "/sample-003.npy"), slurp(path("s2") + "/sample-003.npy"));
  const auto manifest = nlohmann::json::parse(slurp(path("s1") + "/manifest.json"));
  EXPECT_EQ(manifest["sampling"], "mixture");
  EXPECT_EQ(manifest["classes"], nlohmann::json({"walk"}));
}

TEST_F(MixtureCli, ClassConditionalSamplesDecodeNearThatClass) {
  for (const char* name : {"walk", "raise-up-both-hands"}) {
    auto r = test::run_natlab("evaluate" + common() + " --sampling mixture --classes " + name +
                              " --samples 40 --threads 1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto s = nlohmann::json::parse(r.output)["samples"];
    EXPECT_GE(s["gen"]["class_counts"].value(name, 0), 34) << name << ": " << s["gen"].dump();
    for (const char* key : {"precision", "recall", "standing_share", "backwards_share_of_moving",
                            "nearest_clip_mm", "classes_covered"})
      EXPECT_TRUE(s["gen"].contains(key)) << key;
    EXPECT_TRUE(s["memorisation"].contains("gen_closer_than_orig_median"));
  }
}

TEST_F(MixtureCli, Errors) {
  const std::string bare = path("bare.pt");
  Model(Model::load(path("m.pt")).config()).save(bare, false);
  auto r =
      test::run_natlab("sample --model " + bare + " --sampling mixture --n 2 --out " + path("e1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("sampling 'mixture' needs the mixture prior, and this model has none"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("sample --model " + path("m.pt") + " --classes walk --n 2 --out " +
                       path("e2"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("drawing from chosen classes needs sampling 'mixture', not 'prior'"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("sample --model " + path("m.pt") +
                       " --sampling mixture --classes run --n 2 --out " + path("e3"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(
                "'run' is not a class of the model's training clips (raise-up-both-hands, walk)"),
            std::string::npos)
      << r.output;
}

TEST_F(MixtureCli, GenMatchesTheClassMixOfOrig) {
  std::ofstream(path("match.toml"))
      << "[stimuli]\ndataset = \"" << path("two.npz") << "\"\nmodel = \"" << path("m.pt")
      << "\"\n[stimuli.gen]\ncount = 4\nsampling = \"mixture\"\nmatch = \"orig\"\n"
         "[stimuli.orig]\ncount = 4\n[stimuli.bln]\ncount = 0\n";
  auto r = test::run_natlab("stimuli build " + path("match.toml") + " --out " + path("set"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto manifest = nlohmann::json::parse(slurp(path("set") + "/manifest.json"));
  std::multiset<std::string> orig, gen;
  for (const auto& s : manifest["stimuli"])
    (s["category"] == "Gen" ? gen : orig).insert(s["provenance"]["class"].get<std::string>());
  EXPECT_EQ(gen.size(), 4u);
  EXPECT_EQ(gen, orig);
}

}  // namespace
}  // namespace natlab
