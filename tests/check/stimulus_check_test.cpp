// natlab stimuli check (stimuli/stimulus_check.hpp, app/commands_stimuli_check.cpp): a planted
// artefact is found and named, real against real stays at chance, and a bad set is a clear error.
#include "stimuli/stimulus_check.hpp"

#include <fstream>
#include <map>
#include <random>

#include "core/npy.hpp"
#include "motion/motion_io.hpp"
#include "motion/skeleton.hpp"
#include "real_clips.hpp"

namespace natlab {
namespace {

// Each bone of each frame scaled by 1 + sigma * N(0, 1): bones that change length.
Motion jitter_bones(const Motion& m, double sigma, std::mt19937_64& rng) {
  std::normal_distribution<double> z(0, 1);
  const auto& parents = standard_skeleton().parents;
  Motion out = m;
  for (int f = 0; f < m.frames; ++f)
    for (int j = 1; j < m.joints; ++j) {
      const int p = parents[static_cast<std::size_t>(j)];
      const Vec3 bone = m.position(f, j) - m.position(f, p);
      out.set(f, j, out.position(f, p) + bone * (1 + sigma * z(rng)));
    }
  return out;
}

StimulusCheckOptions quick() {
  StimulusCheckOptions o;
  o.test.repeats = 3;
  o.test.bootstrap = 500;
  return o;
}

const nlohmann::json& pair_of(const nlohmann::json& pairs, const std::string& a) {
  for (const auto& p : pairs)
    if (p.at("a") == a) return p;
  throw std::runtime_error("no pair " + a);
}

TEST(StimulusCheck, PlantedBoneNoiseIsFoundAndNamed) {
  const auto& real = test::real_clips();
  ASSERT_GE(real.size(), 40u);
  std::mt19937_64 rng(11);
  std::vector<CheckedStimulus> set;
  for (int i = 0; i < 20; ++i) {
    set.push_back({"o" + std::to_string(i), "Orig", real[static_cast<std::size_t>(i)]});
    set.push_back({"g" + std::to_string(i), "Gen",
                   jitter_bones(real[static_cast<std::size_t>(20 + i)], 0.02, rng)});
  }
  const nlohmann::json pairs = compare_categories(set, quick());
  ASSERT_EQ(pairs.size(), 1u);  // only Gen-Orig: no Bln
  const auto& p = pair_of(pairs, "Gen");
  EXPECT_GT(p.at("auc").get<double>(), 0.95) << p.dump(1).substr(0, 2000);
  const std::string top = p.at("top_features")[0].at("name");
  EXPECT_EQ(top.rfind("bone_", 0), 0u) << top;
  const std::string said = p.at("top_features")[0].at("sentence");
  EXPECT_NE(said.find("In Gen, "), std::string::npos) << said;
  EXPECT_NE(said.find("length more than in Orig"), std::string::npos) << said;
}

TEST(StimulusCheck, PositionNoiseIsFound) {
  const auto& real = test::real_clips();
  std::mt19937_64 rng(12);
  std::normal_distribution<double> z(0, 0.01);  // 1 cm per joint and frame
  std::vector<CheckedStimulus> set;
  for (int i = 0; i < 20; ++i) {
    Motion noisy = real[static_cast<std::size_t>(20 + i)];
    for (float& v : noisy.xyz) v += static_cast<float>(z(rng));
    set.push_back({"o" + std::to_string(i), "Orig", real[static_cast<std::size_t>(i)]});
    set.push_back({"g" + std::to_string(i), "Gen", std::move(noisy)});
  }
  const nlohmann::json pairs = compare_categories(set, quick());
  const auto& p = pair_of(pairs, "Gen");
  EXPECT_GT(p.at("auc").get<double>(), 0.95);
  EXPECT_GT(p.at("top_features")[0].at("folded_auc").get<double>(), 0.99);
}

TEST(StimulusCheck, RealAgainstRealStaysNearChance) {
  const auto& real = test::real_clip_set();
  ASSERT_GE(real.motions.size(), 80u);
  // Two halves of real clips, whole takes alternating between them (in the dataset's order, so
  // both halves draw from every class of the test split).
  std::vector<const Motion*> a, b;
  std::map<int, std::size_t> take_rank;
  for (std::size_t i = 0; i < real.motions.size(); ++i) {
    const std::size_t rank = take_rank.emplace(real.takes[i], take_rank.size()).first->second;
    (rank % 2 ? a : b).push_back(&real.motions[i]);
  }
  const nlohmann::json p = compare_motion_groups("A", a, "B", b, quick());
  EXPECT_NEAR(p.at("auc").get<double>(), 0.5, 0.15) << p.at("top_features").dump(1);
}

// A stimulus set on disk: the motions as .npy and a manifest naming the shipped dataset.
void write_set(const std::string& dir, const std::vector<CheckedStimulus>& stimuli,
               const std::string& dataset) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : stimuli) {
    save_motion_npy(dir + "/" + s.id + ".npy", s.motion);
    list.push_back({{"id", s.id},
                    {"category", s.category},
                    {"file", s.id + ".npy"},
                    {"video", s.id + ".mp4"},
                    {"frames", s.motion.frames}});
  }
  nlohmann::json m = {{"format", "natlab-stimulus-set"},
                      {"version", 1},
                      {"fps", 60},
                      {"dataset", dataset},
                      {"stimuli", list}};
  std::ofstream(dir + "/manifest.json") << m.dump(1);
}

TEST(StimulusCheckCli, WritesCheckJsonAndRunsTheControl) {
  test::TempDir dir;
  const auto& real = test::real_clips();
  std::vector<CheckedStimulus> set;
  std::mt19937_64 rng(13);
  for (int i = 0; i < 8; ++i) {
    set.push_back({"o" + std::to_string(i), "Orig", real[static_cast<std::size_t>(i)]});
    set.push_back({"g" + std::to_string(i), "Gen",
                   jitter_bones(real[static_cast<std::size_t>(8 + i)], 0.03, rng)});
  }
  write_set(dir.path.string(), set, test::shipped_dataset());
  auto r = test::run_natlab("stimuli check " + dir.path.string() + " --repeats 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Gen-Orig"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("control"), std::string::npos) << r.output;
  std::ifstream in(dir / "check.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j.at("format"), kStimulusCheckFormat);
  EXPECT_EQ(j.at("pairs").size(), 1u);
  ASSERT_EQ(j.at("stimuli").size(), 16u);
  EXPECT_EQ(j.at("stimuli")[0].at("features").size(), j.at("feature_names").size());
  EXPECT_EQ(j.at("control").at("status"), "done") << j.at("control").dump();
  EXPECT_EQ(j.at("control").at("n_train"), 15);  // the Orig count, at least 15
  EXPECT_TRUE(read_current_check(dir.path.string(), [] {
    StimulusCheckOptions o;
    o.test.repeats = 2;
    return o;
  }()));
  EXPECT_FALSE(read_current_check(dir.path.string(), StimulusCheckOptions{}));  // other options
}

TEST(StimulusCheckCli, MissingDatasetSkipsTheControl) {
  test::TempDir dir;
  const auto& real = test::real_clips();
  std::vector<CheckedStimulus> set;
  for (int i = 0; i < 6; ++i)
    set.push_back(
        {"s" + std::to_string(i), i % 2 ? "Orig" : "Bln", real[static_cast<std::size_t>(i)]});
  write_set(dir.path.string(), set, "/nonexistent/data.npz");
  auto r = test::run_shell("NATLAB_HOME=/nonexistent " + std::string(NATLAB_BINARY) +
                           " stimuli check " + dir.path.string() + " --repeats 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("control: skipped, no dataset found (tried /nonexistent/data.npz"),
            std::string::npos)
      << r.output;
}

TEST(StimulusCheckCli, BadSetsAreClearErrors) {
  test::TempDir dir;
  auto r = test::run_natlab("stimuli check " + dir / "absent");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir / "absent" + ": not a stimulus set (no manifest.json"),
            std::string::npos)
      << r.output;

  std::ofstream(dir / "manifest.json") << "{ not json";
  r = test::run_natlab("stimuli check " + dir.path.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir / "manifest.json" + ": not JSON"), std::string::npos) << r.output;

  write_set(dir.path.string(), {{"a1", "Orig", test::real_clips()[0]}}, "");
  std::ofstream(dir / "a1.npy") << "not a numpy file";
  r = test::run_natlab("stimuli check " + dir.path.string());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(dir / "a1.npy"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "check.json"));
}

}  // namespace
}  // namespace natlab
