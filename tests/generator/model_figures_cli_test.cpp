// natlab figure latent | trajectory | training from the command line, on a tiny model trained
// for one epoch on a few real clips: valid PNG and SVG files, clear errors, and which executable
// runs which figure (the model's in natlab-model, the log's without libtorch).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include "generator/model.hpp"
#include "test_support.hpp"
#include "dataset_subset.hpp"

namespace natlab {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

bool is_png(const std::string& path) { return slurp(path).substr(0, 8) == "\x89PNG\r\n\x1a\n"; }
bool is_svg(const std::string& path) {
  const std::string s = slurp(path);
  return s.find("<svg") != std::string::npos && s.find("</svg>") != std::string::npos;
}

class FigureCli : public ::testing::Test {
 protected:
  // 8 training and 6 test clips of the shipped dataset, and a tiny model trained on them.
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    const Dataset full =
        load_dataset((std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path() / "data" /
                      "bandai-namco.npz")
                         .string());
    std::vector<int> picked;
    for (bool test : {false, true}) {
      const auto idx = full.indices(test);
      for (int k = 0; k < (test ? 6 : 8); ++k)
        picked.push_back(idx[static_cast<std::size_t>(k * 29) % idx.size()]);
    }
    const Dataset ds = test::dataset_subset(full, picked);
    save_dataset(*dir_ / "small.npz", ds, false);
    const auto r =
        test::run_natlab("train --dataset " + *dir_ / "small.npz" + " --out " + *dir_ / "m.pt" +
                         " --epochs 1 --batch 8 --latent 8 --channels 6 8 10 --final-channels 6 "
                         "--threads 1");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& name) { return *dir_ / name; }
  static std::string model_args() {
    return " --model " + path("m.pt") + " --dataset " + path("small.npz");
  }
  static test::TempDir* dir_;
};
test::TempDir* FigureCli::dir_ = nullptr;

TEST_F(FigureCli, LatentWritesPngAndSvg) {
  auto r = test::run_natlab("figure latent" + model_args() + " --samples 10 --out " +
                            path("latent.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_png(path("latent.png")));
  r = test::run_natlab("figure latent" + model_args() +
                       " --method pca --samples 0 --gen drawn --out " + path("latent.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_svg(path("latent.svg")));
  r = test::run_natlab("figure latent" + model_args() + " --out " + path("latent.jpg"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("must end in .png or .svg"), std::string::npos) << r.output;
}

TEST_F(FigureCli, TrajectoryWritesAFigureAndNamesBadJointsAndClips) {
  auto r = test::run_natlab("figure trajectory" + model_args() +
                            " --clip 5 --joints LeftHand,RightFoot --out " + path("t.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_png(path("t.png")));
  r = test::run_natlab("figure trajectory" + model_args() + " --clip 0 --frame global --out " +
                       path("t.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_svg(path("t.svg")));
  r = test::run_natlab("figure trajectory" + model_args() + " --clip 0 --joints LeftHand,Nose" +
                       " --out " + path("x.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--joints: unknown joint 'Nose' (joints: Hips, LeftUpLeg"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("figure trajectory" + model_args() + " --clip 6 --out " + path("x.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(
      r.output.find("--clip 6 out of range: " + path("small.npz") + " has 6 test clips (0 to 5)"),
      std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("x.png")));
}

TEST_F(FigureCli, TrainingDrawsTheModelsLogAndNamesTheBadLine) {
  auto r = test::run_natlab("figure training " + path("m.log.csv") + " --out " + path("log.png"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_png(path("log.png")));
  r = test::run_natlab("figure training " + path("m.log.csv") + " --out " + path("log.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(is_svg(path("log.svg")));
  std::ofstream(path("bad.csv")) << slurp(path("m.log.csv")) << "2,0.5,oops\n";
  r = test::run_natlab("figure training " + path("bad.csv") + " --out " + path("bad.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("natlab: error: " + path("bad.csv") + ":3: 3 fields, the header has 10"),
            std::string::npos)
      << r.output;
  // The motion figure still takes its motion, and asks for it.
  r = test::run_natlab("figure --out " + path("y.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("give a motion and --out"), std::string::npos) << r.output;
}

// The model's figures run in natlab-model, the log's and the motion's without libtorch.
TEST_F(FigureCli, OnlyTheModelsFiguresLoadLibtorch) {
  auto loads_torch = [](const std::string& args) {
    const auto r = test::run_shell("env LD_DEBUG=libs " + std::string(NATLAB_BINARY) + " " + args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
    return r.output.find("find library=libtorch") != std::string::npos;
  };
  EXPECT_TRUE(loads_torch("figure latent --help"));
  EXPECT_TRUE(loads_torch("figure trajectory --help"));
  EXPECT_FALSE(loads_torch("figure training --help"));
  EXPECT_FALSE(loads_torch("figure --help"));
  const auto r = test::run_natlab("figure latent --help");
  EXPECT_NE(r.output.find("--perplexity"), std::string::npos) << r.output;
  EXPECT_NE(test::run_natlab("figure --help").output.find("trajectory"), std::string::npos);
}

}  // namespace
}  // namespace natlab
