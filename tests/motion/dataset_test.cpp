// Datasets: the windowing rule per take, the stratified split, normalisation, the file
// format, and decoded clips reproducing the source joint positions.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>

#include "core/error.hpp"
#include "core/npz.hpp"
#include "motion/dataset_builder.hpp"
#include "motion/import.hpp"
#include "motion/reference_skeleton.hpp"
#include "test_support.hpp"

using namespace natlab;

namespace {

std::string fixtures() { return test::fixture("bvh/bandai-namco"); }

double max_clip_error(const Dataset& ds, const std::vector<std::string>& roots, int step) {
  double worst = 0;
  std::map<int, Motion> takes;
  for (int i = 0; i < ds.size(); i += step) {
    const auto& prov = ds.provenance[static_cast<std::size_t>(i)];
    if (!takes.count(prov.source)) {
      std::string path;
      for (const auto& r : roots)
        if (std::filesystem::exists(r + "/" + ds.sources[static_cast<std::size_t>(prov.source)]))
          path = r + "/" + ds.sources[static_cast<std::size_t>(prov.source)];
      takes[prov.source] = import_bvh(path);
    }
    const Motion& take = takes[prov.source];
    Motion decoded = decode_motion(ds.clip(i), ds.window, ds.fps, ds.origin(i));
    std::vector<int> idx = make_windows(take.frames, {ds.window, 120})[0].frame_indices;
    for (int t = 0; t < ds.window; ++t) {
      int f = prov.padded ? idx[static_cast<std::size_t>(t)] : prov.start + t;
      for (int j = 0; j < 21; ++j)
        worst = std::max(worst, (decoded.position(t, j) - take.position(f, j)).norm());
    }
  }
  return worst;
}

// The default split is by take: every clip of a take is on one side, and round(fraction · n)
// of each class's n takes are on the test side.
void check_split(const Dataset& ds, double fraction) {
  std::map<int, int> take_side, take_label;
  for (int i = 0; i < ds.size(); ++i) {
    int take = ds.provenance[static_cast<std::size_t>(i)].source;
    int side = ds.is_test[static_cast<std::size_t>(i)];
    auto [it, fresh] = take_side.emplace(take, side);
    ASSERT_TRUE(fresh || it->second == side)
        << "take " << ds.sources[static_cast<std::size_t>(take)] << " is on both sides";
    take_label[take] = ds.labels[static_cast<std::size_t>(i)];
  }
  std::map<int, int> total, test;
  for (auto [take, label] : take_label) total[label]++, test[label] += take_side[take];
  for (auto [label, n] : total)
    EXPECT_EQ(test[label], static_cast<int>(std::floor(fraction * n + 0.5)))
        << ds.label_names[static_cast<std::size_t>(label)];
}

}  // namespace

TEST(Dataset, FixtureTakesGiveTheWindowsOfTheRuleAndLabelsFromTheirJson) {
  Dataset ds = build_dataset({fixtures()}, {});
  EXPECT_EQ(ds.label_names,
            (std::vector<std::string>{"bow", "kick", "run", "walk", "wave-both-hands"}));
  ASSERT_EQ(ds.sources.size(), 6u);
  std::map<int, int> per_take;
  for (const auto& p : ds.provenance) per_take[p.source]++;
  for (std::size_t s = 0; s < ds.sources.size(); ++s) {
    Motion m = import_bvh(fixtures() + "/" + ds.sources[s]);
    EXPECT_EQ(per_take[static_cast<int>(s)], window_count(m.frames)) << ds.sources[s];
  }
  EXPECT_EQ(ds.clips.size(), static_cast<std::size_t>(ds.size()) * 240 * 66);
  check_split(ds, 0.1);
}

TEST(Dataset, DecodedClipsReproduceTheSourceJointPositions) {
  DatasetBuildOptions quantized;
  quantized.quantize = true;
  EXPECT_LT(max_clip_error(build_dataset({fixtures()}, {}), {fixtures()}, 1), 1e-3);
  EXPECT_LT(max_clip_error(build_dataset({fixtures()}, quantized), {fixtures()}, 1), 1e-3);
}

TEST(Dataset, SplitIsSeededAndStratified) {
  std::vector<std::int32_t> labels;
  for (int c = 0; c < 4; ++c)
    for (int k = 0; k < 5 + 10 * c; ++k) labels.push_back(c);  // 5, 15, 25, 35 clips
  auto a = stratified_split(labels, 0.1, 7), b = stratified_split(labels, 0.1, 7),
       c = stratified_split(labels, 0.1, 8);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::map<int, int> test;
  for (std::size_t i = 0; i < labels.size(); ++i) test[labels[i]] += a[i];
  EXPECT_EQ(test[0], 1);  // 0.5 rounds up
  EXPECT_EQ(test[1], 2);  // 1.5
  EXPECT_EQ(test[2], 3);  // 2.5
  EXPECT_EQ(test[3], 4);  // 3.5
}

TEST(Dataset, NormalisationIsThatOfTheTrainingPart) {
  Dataset ds = build_dataset({fixtures()}, {});
  ASSERT_EQ(ds.mean.size(), 66u);
  double sum = 0;
  long n = 0;
  for (int i : ds.indices(false))
    for (int t = 0; t < 240; ++t, ++n) sum += ds.clip(i)[t * 66 + 64];
  EXPECT_NEAR(ds.mean[64], sum / static_cast<double>(n), 1e-6);
  EXPECT_FLOAT_EQ(ds.std[0], 0.0f);  // Hips local x never varies: a constant channel
  EXPECT_GT(ds.std[3 * joint::LeftHand + 1], 0.01f);
}

TEST(Dataset, SavesAndLoadsLosslessly) {
  test::TempDir dir;
  Dataset ds = build_dataset({fixtures()}, {});
  save_dataset(dir / "d.npz", ds);
  Dataset back = load_dataset(dir / "d.npz");
  EXPECT_EQ(back.clips, ds.clips);
  EXPECT_EQ(back.labels, ds.labels);
  EXPECT_EQ(back.is_test, ds.is_test);
  EXPECT_EQ(back.label_names, ds.label_names);
  EXPECT_EQ(back.sources, ds.sources);
  EXPECT_EQ(back.fingerprint(), ds.fingerprint());
  EXPECT_EQ(back.mean, ds.mean);
  EXPECT_EQ(back.skeleton.names, standard_skeleton().names);
  auto archive = npz::load(dir / "d.npz");
  auto meta = nlohmann::json::parse(archive.text_members.at("meta.json"));
  EXPECT_EQ(meta["format"], "natlab-dataset");
  EXPECT_EQ(meta["version"], 1);
}

TEST(Dataset, TimeReversedClipPlaysBackwards) {
  Dataset ds = build_dataset({fixtures()}, {});
  std::vector<float> rev = time_reversed_clip(ds.clip(0), 240, ds.origin(0), 60);
  ASSERT_EQ(rev.size(), 240u * 66u);
  // Pose shapes: reversed frame t has the body-local pose of forward frame 239 - t.
  for (int t = 0; t < 240; t += 30)
    for (int d = 0; d < 63; ++d)
      ASSERT_NEAR(rev[static_cast<std::size_t>(t * 66 + d)], ds.clip(0)[(239 - t) * 66 + d], 1e-4);
  // The root walks the other way: forward speed flips sign.
  EXPECT_NEAR(rev[100 * 66 + 64], -ds.clip(0)[138 * 66 + 64], 2e-3);
}

TEST(Dataset, LoadErrorsSayWhatIsWrong) {
  test::TempDir dir;
  auto message = [](const std::string& path) {
    try {
      load_dataset(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(message(dir / "none.npz"), "cannot open " + (dir / "none.npz") + ": no such file");
  std::ofstream(dir / "junk.npz") << "not a zip";
  EXPECT_EQ(message(dir / "junk.npz"),
            "cannot open " + (dir / "junk.npz") + ": not an .npz archive");
  npz::Archive a;
  a.text_members["meta.json"] = R"({"format": "natlab-dataset", "version": 9})";
  npz::save(dir / "v9.npz", a, false);
  EXPECT_EQ(message(dir / "v9.npz"),
            dir / "v9.npz" +
                ": dataset format version 9 is not supported (this natlab reads versions 1 and 2)");
}

TEST(Dataset, UnknownLabelRuleAndMissingInputAreErrors) {
  DatasetBuildOptions options;
  options.label.kind = "colour";
  EXPECT_THROW(build_dataset({fixtures()}, options), Error);
  EXPECT_THROW(build_dataset({"/nonexistent"}, {}), Error);
}

TEST(Dataset, SharedBandaiDataFollowsTheWindowingRuleForEveryTake) {
  NATLAB_REQUIRE_SHARED_DATA();
  std::string root = test::shared_data() + "/bandai-namco";
  Dataset ds = build_dataset({root}, {});
  EXPECT_EQ(ds.sources.size(), 524u);
  std::map<int, int> per_take;
  for (const auto& p : ds.provenance) per_take[p.source]++;
  for (std::size_t s = 0; s < ds.sources.size(); s += 13) {
    Motion m = import_bvh(root + "/" + ds.sources[s]);
    EXPECT_EQ(per_take[static_cast<int>(s)], window_count(m.frames)) << ds.sources[s];
  }
  check_split(ds, 0.1);
  EXPECT_LT(max_clip_error(ds, {root}, 37), 1e-3);
}

TEST(Dataset, ShippedDefaultDatasetIsTheBandaiBuild) {
  // natlab dataset build ../shared/data/bandai-namco ../shared/data/bandai-namco-extra --quantize
  Dataset ds = load_dataset(std::string(NATLAB_TEST_DATA) + "/../../data/bandai-namco.npz");
  EXPECT_EQ(ds.sources.size(), 1431u);
  EXPECT_EQ(ds.size(), 2236);
  EXPECT_EQ(ds.label_names.size(), 24u);
  check_split(ds, 0.1);
  EXPECT_EQ(ds.build.value("split_by", std::string()), "take");
  EXPECT_EQ(ReferenceSkeleton::from_json(ds.build.at("reference_skeleton")).bone_length,
            standard_reference().bone_length);
  NATLAB_REQUIRE_SHARED_DATA();
  EXPECT_LT(
      max_clip_error(
          ds, {test::shared_data() + "/bandai-namco", test::shared_data() + "/bandai-namco-extra"},
          29),
      1e-3);
}

TEST(Dataset, SplitByClipIsTheThesisRule) {
  DatasetBuildOptions by_clip;
  by_clip.split_by = "clip";
  Dataset ds = build_dataset({fixtures()}, by_clip);
  std::map<int, int> total, test;
  for (int i = 0; i < ds.size(); ++i)
    total[ds.labels[static_cast<std::size_t>(i)]]++,
        test[ds.labels[static_cast<std::size_t>(i)]] += ds.is_test[static_cast<std::size_t>(i)];
  for (auto [label, n] : total) EXPECT_EQ(test[label], static_cast<int>(std::floor(0.1 * n + 0.5)));
  by_clip.split_by = "takes";
  EXPECT_EQ(test::thrown_message([&] { build_dataset({fixtures()}, by_clip); }),
            "unknown split rule 'takes' (expected take or clip)");
}

TEST(Dataset, MirroredClipSwapsSidesAndMirrorsThePath) {
  Dataset ds = build_dataset({fixtures()}, {});
  const float* clip = ds.clip(0);
  std::vector<float> m = mirrored_clip(clip, ds.window);
  EXPECT_EQ(mirrored_clip(m.data(), ds.window),
            std::vector<float>(clip, clip + ds.clip_floats()));  // twice: itself
  Motion a = decode_motion(clip, ds.window, ds.fps), b = decode_motion(m.data(), ds.window, ds.fps);
  const int pairs[][2] = {{joint::Hips, joint::Hips},
                          {joint::LeftFoot, joint::RightFoot},
                          {joint::LeftHand, joint::RightHand},
                          {joint::Head, joint::Head},
                          {joint::RightToeBase, joint::LeftToeBase}};
  for (int t = 0; t < ds.window; t += 7)
    for (auto [j, k] : pairs) {
      Vec3 p = a.position(t, j), q = b.position(t, k);
      ASSERT_NEAR(q.x, -p.x, 1e-3) << t;  // the whole path is the mirror image, not just the pose
      ASSERT_NEAR(q.y, p.y, 1e-6);
      ASSERT_NEAR(q.z, p.z, 1e-3);
    }
}
