// natlab train / sample / encode / interpolate / evaluate from the command line.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "core/npy.hpp"
#include "generator/model.hpp"
#include "motion/motion_io.hpp"
#include "test_support.hpp"
#include "dataset_subset.hpp"

namespace natlab {
namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::string repo_dataset() {
  return (std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path() / "data" /
          "bandai-namco.npz")
      .string();
}

// A tiny dataset file of real clips and a tiny model trained on it for one epoch, shared by the tests.
class ModelCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new test::TempDir;
    Dataset full = load_dataset(repo_dataset());
    std::vector<int> picked;
    for (bool test : {false, true}) {
      auto idx = full.indices(test);
      for (int k = 0; k < (test ? 3 : 6); ++k)
        picked.push_back(idx[static_cast<std::size_t>(k * 13) % idx.size()]);
    }
    const Dataset ds = test::dataset_subset(full, picked);
    save_dataset(*dir_ / "small.npz", ds, false);
    auto r =
        test::run_natlab("train --dataset " + *dir_ / "small.npz" + " --out " + *dir_ / "m.pt" +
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
  for (const char* cmd : {"encode", "interpolate", "evaluate"})
    EXPECT_EQ(test::run_natlab(std::string(cmd) + " --help").exit_code, 0);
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
  auto a =
      test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 4 --out " + path("sa"));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  auto b =
      test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 4 --out " + path("sb"));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto c =
      test::run_natlab("sample --model " + path("m.pt") + " --n 3 --seed 5 --out " + path("sc"));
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
  auto r = test::run_natlab("encode --model " + path("m.pt") + " --dataset " + path("small.npz") +
                            " --out " + path("codes.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(path("codes.npz")));
  r = test::run_natlab("interpolate --model " + path("m.pt") + " --dataset " + path("small.npz") +
                       " --a 0 --b 7 --steps 4 --out " + path("blend"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(std::filesystem::exists(path("blend") + "/step-003.npy"));
  auto z = npy::to_f32(npy::load(path("blend") + "/latents.npy"), "latents");
  ASSERT_EQ(z.size(), 4u * 8u);
  for (int k = 0; k < 8; ++k)  // the midpoints lie on the segment between the ends
    EXPECT_NEAR(z[static_cast<std::size_t>(8 + k)],
                (2 * z[static_cast<std::size_t>(k)] + z[static_cast<std::size_t>(24 + k)]) / 3,
                1e-5);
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
  r = test::run_natlab("train --dataset " + path("small.npz") + " --out " +
                       path("no/such/dir/m.pt") +
                       " --epochs 1 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot write model"), std::string::npos) << r.output;
  r = test::run_natlab("train --out " + path("z.pt") + " --resume " + path("m.pt") + " --dataset " +
                       repo_dataset() + " --epochs 2");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("different dataset"), std::string::npos) << r.output;
}

// ---- Outputs never destroy inputs; seeds, steps and temporary files (class 3 and 8)

// A PID that ran and has ended (a child that exited and was reaped).
pid_t dead_pid() {
  pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

// A folder that looks like a stimulus set: its manifest is the only record of the categories.
std::string fake_stimulus_set(const std::string& dir) {
  std::filesystem::create_directories(dir);
  const std::string manifest =
      R"({"format": "natlab-stimulus-set", "version": 1, "stimuli": [{"id": "abc123", "category": "Gen", "file": "abc123.npy"}]})";
  std::ofstream(dir + "/manifest.json") << manifest;
  return manifest;
}

TEST_F(ModelCli, SeedIsParsedExactly) {
  for (const char* seed : {"-1", "18446744073709551616", "99999999999999999999999", "1e3", "+1"}) {
    auto r = test::run_natlab("sample --model " + path("m.pt") + " --n 1 --seed " + seed +
                              " --out " + path("seed-bad"));
    EXPECT_NE(r.exit_code, 0) << seed << "\n" << r.output;
    EXPECT_NE(r.output.find("--seed: a seed is a whole number 0..2^64-1 (0..18446744073709551615)"),
              std::string::npos)
        << r.output;
    EXPECT_FALSE(std::filesystem::exists(path("seed-bad")));
  }
  auto r = test::run_natlab("sample --model " + path("m.pt") +
                            " --n 1 --seed 18446744073709551615 --out " + path("seed-max"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto manifest = nlohmann::json::parse(slurp(path("seed-max") + "/manifest.json"));
  EXPECT_EQ(manifest["seed"].get<std::uint64_t>(), 18446744073709551615ull);
  r = test::run_natlab("train --dataset " + path("small.npz") + " --out " + path("seed.pt") +
                       " --seed -1 --epochs 1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--seed: a seed is a whole number"), std::string::npos) << r.output;
}

TEST_F(ModelCli, SampleAndInterpolateNeverReplaceAStimulusSet) {
  const std::string set = path("a-set"), manifest = fake_stimulus_set(set);
  for (const char* force : {"", " --force"}) {
    auto r = test::run_natlab("sample --model " + path("m.pt") + " --n 2 --out " + set + force);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("natlab: error: --out " + set +
                            " holds a stimulus set: its manifest.json is the only record of "
                            "which stimulus is Gen, Orig or Bln, and sample would replace it; "
                            "choose another folder"),
              std::string::npos)
        << r.output;
    r = test::run_natlab("interpolate --model " + path("m.pt") + " --dataset " + path("small.npz") +
                         " --a 0 --b 1 --out " + set + force);
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("and interpolate would replace it"), std::string::npos) << r.output;
  }
  EXPECT_EQ(slurp(set + "/manifest.json"), manifest);
  EXPECT_FALSE(std::filesystem::exists(set + "/sample-000.npy"));
  EXPECT_FALSE(std::filesystem::exists(set + "/step-000.npy"));
}

TEST_F(ModelCli, SampleNeedsForceForAFolderThatIsNotEmptyAndReplacesOnlyItsOwnFiles) {
  namespace fs = std::filesystem;
  const std::string dir = path("mixed");
  fs::create_directories(dir);
  std::ofstream(dir + "/notes.txt") << "mine";
  auto r = test::run_natlab("sample --model " + path("m.pt") + " --n 3 --out " + dir);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + dir +
                          " is not empty; choose an empty or new folder, or pass --force"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir + "/manifest.json"));
  r = test::run_natlab("sample --model " + path("m.pt") + " --n 3 --out " + dir + " --force");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ofstream(dir + "/sample-002.mp4") << "an old video";
  r = test::run_natlab("sample --model " + path("m.pt") + " --n 2 --seed 7 --out " + dir +
                       " --force");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/sample-001.npy"));
  EXPECT_FALSE(fs::exists(dir + "/sample-002.npy"));  // the earlier sample's, named by its manifest
  EXPECT_FALSE(fs::exists(dir + "/sample-002.mp4"));
  EXPECT_EQ(slurp(dir + "/notes.txt"), "mine");
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  EXPECT_EQ(nlohmann::json::parse(slurp(dir + "/manifest.json"))["files"].size(), 2u);
}

TEST_F(ModelCli, EncodeAndTrainNeverOverwriteTheirInputs) {
  const std::string data = slurp(path("small.npz")), model = slurp(path("m.pt"));
  auto r = test::run_natlab("encode --model " + path("m.pt") + " --dataset " + path("small.npz") +
                            " --out " + path("small.npz"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + path("small.npz") + " is the --dataset input"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("encode --model " + path("m.pt") + " --dataset " + path("small.npz") +
                       " --out " + path("m.pt"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is the --model input"), std::string::npos) << r.output;
  r = test::run_natlab("encode --model " + path("m.pt") + " --dataset " + path("small.npz") +
                       " --out /dev/full");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("--out /dev/full exists and is a device"), std::string::npos) << r.output;
  const std::string tiny = " --epochs 1 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6";
  r = test::run_natlab("train --dataset " + path("small.npz") + " --out " + path("small.npz") +
                       tiny);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + path("small.npz") + " is the --dataset input"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("train --dataset " + path("small.npz") + " --resume " + path("m.pt") +
                       " --out " + path("m.pt") + tiny);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("is the --resume input"), std::string::npos) << r.output;
  std::filesystem::create_directory(path("dir.log.csv"));
  r = test::run_natlab("train --dataset " + path("small.npz") + " --out " + path("dir.pt") + tiny);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("the training log " + path("dir.log.csv") + " exists and is a folder"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(slurp(path("small.npz")), data);
  EXPECT_EQ(slurp(path("m.pt")), model);
  EXPECT_TRUE(std::filesystem::is_character_file("/dev/full"));
}

TEST_F(ModelCli, InterpolateStepsHaveALimit) {
  for (const char* steps : {"10000", "1001", "1"}) {
    auto r =
        test::run_natlab("interpolate --model " + path("m.pt") + " --dataset " + path("small.npz") +
                         " --a 0 --b 1 --steps " + steps + " --out " + path("many"));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(
        r.output.find(std::string("natlab: error: --steps ") + steps +
                      ": give 2..1000 blends (both ends included; each blend is a motion file)"),
        std::string::npos)
        << r.output;
    EXPECT_FALSE(std::filesystem::exists(path("many")));
  }
}

TEST_F(ModelCli, TrainRemovesStaleTemporaryFilesOfAKilledRun) {
  const std::string dead = std::to_string(dead_pid()), live = std::to_string(getpid());
  for (const auto& f : {"t.pt.tmp-" + dead, "t.last.pt.tmp-" + dead, "t.last.pt.tmp-" + live,
                        "other.pt.tmp-" + dead})
    std::ofstream(path(f)) << "half a model";
  auto r =
      test::run_natlab("train --dataset " + path("small.npz") + " --out " + path("t.pt") +
                       " --epochs 1 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("t.pt.tmp-" + dead)));
  EXPECT_FALSE(std::filesystem::exists(path("t.last.pt.tmp-" + dead)));
  EXPECT_TRUE(std::filesystem::exists(path("t.last.pt.tmp-" + live)));  // a running process's
  EXPECT_TRUE(std::filesystem::exists(path("other.pt.tmp-" + dead)));   // another output's
}

TEST_F(ModelCli, TrainStopsCleanlyOnSigterm) {
  // Killed with SIGTERM after its first epoch: it saves the checkpoint, says so, exits 143 and
  // leaves no temporary file.
  const std::string dir = path("term");
  std::filesystem::create_directories(dir);
  auto r = test::run_shell(
      std::string(NATLAB_BINARY) + " train --dataset " + path("small.npz") + " --out " + dir +
      "/t.pt --epochs 100000 --batch 6 --latent 8 --channels 6 8 10 --final-channels 6 & pid=$!; "
      "for i in $(seq 600); do [ -s " +
      dir +
      "/t.log.csv ] && break; sleep 0.1; done; "
      "kill -TERM $pid; wait $pid; echo rc=$?");
  EXPECT_NE(r.output.find("interrupted after epoch"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rc=143"), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(dir + "/t.last.pt"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

}  // namespace
}  // namespace natlab
