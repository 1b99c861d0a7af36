// Stimulus sets and the protocol file: counts and provenance in the manifest, Bln equals the
// blend of its sources, reproducibility, protocol errors with file:line:key, too many Orig.
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.hpp"
#include "core/paths.hpp"
#include "motion/naturalness_cues.hpp"
#include "generator/protocol.hpp"
#include "generator/stimulus_set.hpp"
#include "motion/motion_io.hpp"
#include "motion/representation.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

const Dataset& dataset() {
  static const Dataset ds = load_dataset(paths::default_dataset());
  return ds;
}

Protocol no_gen(int orig = 6, int bln = 4) {
  Protocol p = parse_protocol("[stimuli.gen]\ncount = 0\n", "test.toml");
  p.stimuli.orig = orig;
  p.stimuli.bln = bln;
  return p;
}

std::string error_of(const std::string& text) {
  try {
    parse_protocol(text, "study.toml");
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Protocol, ShippedProtocolIsTheThesisStudy) {
  Protocol p = load_protocol(paths::home() + "/protocols/naturalness.toml");
  EXPECT_EQ(p.stimuli.gen, 15);
  EXPECT_EQ(p.stimuli.orig, 15);
  EXPECT_EQ(p.stimuli.bln, 15);
  EXPECT_EQ(p.stimuli.frames, 240);
  EXPECT_EQ(p.stimuli.fps, 60);
  EXPECT_DOUBLE_EQ(p.stimuli.bln_weight, 0.5);
  // The file spells out the defaults.
  Protocol d = parse_protocol("", "empty.toml");
  EXPECT_EQ(p.render.style.width, d.render.style.width);
  EXPECT_EQ(p.render.style.bone_width_px, d.render.style.bone_width_px);
  EXPECT_EQ(p.render.style.samples, d.render.style.samples);
  EXPECT_EQ(p.render.camera.azimuth_deg, d.render.camera.azimuth_deg);
  EXPECT_EQ(p.render.video.crf, d.render.video.crf);
  EXPECT_FALSE(p.render.style.floor_line);
  EXPECT_FALSE(p.render.style.shadow);
}

TEST(Protocol, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("[render]\nwidth = 1280\nbone_widht = 3\n"), "study.toml:3: render.bone_widht: unknown key");
  EXPECT_EQ(error_of("[stimuli.orig]\ncount = \"15\"\n"), "study.toml:2: stimuli.orig.count: expected an integer");
  EXPECT_EQ(error_of("\n[render.camera]\nfollow = \"head\"\n"),
            "study.toml:3: render.camera.follow: must be one of root, fixed, not 'head'");
  EXPECT_EQ(error_of("[render]\nheight = 721\n"), "study.toml:2: render.height: must be even (yuv420p video)");
  EXPECT_EQ(error_of("[stimuli.bln]\nweight = 1.5\n"), "study.toml:2: stimuli.bln.weight: must be in [0, 1], not 1.5");
  EXPECT_EQ(error_of("[render]\nfigure = \"white\"\n").rfind("study.toml:2: render.figure: colour", 0), 0u);
  EXPECT_EQ(error_of("stimuli = 3\n"), "study.toml:1: stimuli: expected a table [stimuli]");
  EXPECT_EQ(error_of("[render]\nshadow = 1\n"), "study.toml:2: render.shadow: expected true or false");
  EXPECT_EQ(error_of("[render\n").rfind("study.toml:1: ", 0), 0u);  // TOML syntax errors too
  EXPECT_EQ(error_of("version = 2\n"), "study.toml:1: version: must be 1..1, not 2");
  EXPECT_EQ(error_of("[session]\nanything = 1\n"), "no error");  // the study app's part
}

TEST(StimulusSet, ManifestCountsProvenanceAndHiddenCategories) {
  StimulusSet set = build_stimulus_set(no_gen(6, 4), {&dataset(), "bandai.npz", nullptr, ""}, 7);
  ASSERT_EQ(set.stimuli.size(), 10u);
  int orig = 0, bln = 0;
  std::set<std::string> ids;
  for (const auto& s : set.stimuli) {
    ids.insert(s.id);
    EXPECT_EQ(s.id.size(), 6u);
    EXPECT_EQ(s.id.find("Orig"), std::string::npos);
    EXPECT_EQ(s.motion.frames, 240);
    EXPECT_EQ(s.motion.joints, 21);
    if (s.category == "Orig") {
      ++orig;
      int clip = s.provenance["clip"];
      EXPECT_EQ(dataset().is_test[static_cast<std::size_t>(clip)], 1);
      EXPECT_TRUE(s.provenance.contains("source"));
      EXPECT_EQ(s.provenance["frames"].size(), 2u);
      EXPECT_LT(s.cues.bone_length_cv, 0.01);  // captured skeletons are rigid
    } else {
      ++bln;
      EXPECT_EQ(s.category, "Bln");
      EXPECT_EQ(set.find(s.provenance["a"])->category, "Orig");
      EXPECT_EQ(set.find(s.provenance["b"])->category, "Orig");
      EXPECT_NE(s.provenance["a"], s.provenance["b"]);
    }
  }
  EXPECT_EQ(orig, 6);
  EXPECT_EQ(bln, 4);
  EXPECT_EQ(ids.size(), 10u);
  nlohmann::json m = set.manifest();
  EXPECT_EQ(m["format"], "natlab-stimulus-set");
  EXPECT_EQ(m["version"], 1);
  EXPECT_EQ(m["stimuli"].size(), 10u);
  EXPECT_TRUE(m["stimuli"][0]["cues"].contains("foot_skating_m_per_s"));
}

TEST(StimulusSet, BlnIsTheBlendOfItsSourcesDecoded) {
  StimulusSet set = build_stimulus_set(no_gen(4, 3), {&dataset(), "d", nullptr, ""}, 3);
  for (const auto& s : set.stimuli) {
    if (s.category != "Bln") continue;
    const float* a = dataset().clip(s.provenance["clips"][0]);
    const float* b = dataset().clip(s.provenance["clips"][1]);
    std::vector<float> blend(dataset().clip_floats());
    for (std::size_t i = 0; i < blend.size(); ++i) blend[i] = 0.5f * a[i] + 0.5f * b[i];
    Motion expected = decode_motion(blend.data(), 240, 60.0, RootState{});
    ASSERT_EQ(expected.xyz.size(), s.motion.xyz.size());
    for (std::size_t i = 0; i < expected.xyz.size(); ++i) ASSERT_FLOAT_EQ(expected.xyz[i], s.motion.xyz[i]) << i;
  }
}

TEST(StimulusSet, SameSeedSameSetOtherSeedOtherSet) {
  StimulusSources src{&dataset(), "d", nullptr, ""};
  StimulusSet a = build_stimulus_set(no_gen(), src, 11), b = build_stimulus_set(no_gen(), src, 11),
              c = build_stimulus_set(no_gen(), src, 12);
  EXPECT_EQ(a.manifest().dump(), b.manifest().dump());
  for (std::size_t i = 0; i < a.stimuli.size(); ++i) EXPECT_EQ(a.stimuli[i].motion.xyz, b.stimuli[i].motion.xyz);
  EXPECT_NE(a.manifest().dump(), c.manifest().dump());
}

TEST(StimulusSet, TooManyOrigSaysHowManyThereAre) {
  int test_clips = static_cast<int>(dataset().indices(true).size());
  try {
    build_stimulus_set(no_gen(test_clips + 1, 0), {&dataset(), "d", nullptr, ""}, 1);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has only " + std::to_string(test_clips)), std::string::npos) << e.what();
  }
  Protocol p = no_gen(2, 0);
  p.stimuli.orig_classes = {"no-such-class"};
  EXPECT_THROW(build_stimulus_set(p, {&dataset(), "d", nullptr, ""}, 1), Error);
  Protocol g = no_gen(2, 0);
  g.stimuli.gen = 3;
  EXPECT_THROW(build_stimulus_set(g, {&dataset(), "d", nullptr, ""}, 1), Error);  // no model given
}

TEST(StimulusSet, CuesSeeSlidingFeetAndStretchingBones) {
  Motion m(60.0, 60, 21);
  for (int f = 0; f < 60; ++f)
    for (int j = 0; j < 21; ++j) m.set(f, j, {0.5 * f / 60.0, j == joint::LeftFoot ? 0.0 : 0.05 * j + 0.02, 0});
  NaturalnessCues c = measure_cues(m);
  EXPECT_NEAR(c.foot_skating, 0.5, 1e-6);  // every foot joint slides at 0.5 m/s on the floor
  EXPECT_NEAR(c.mean_jerk, 0.0, 0.05);  // float32 rounding, amplified by fps³
  for (int f = 0; f < 60; ++f) m.set(f, joint::Head, {0.5 * f / 60.0, 0.6 + 0.2 * (f % 2), 0});
  EXPECT_GT(measure_cues(m).bone_length_cv_max, 0.1);
}

TEST(StimulusSet, CliBuildsWritesMotionFilesAndPrintsMedians) {
  test::TempDir dir;
  {
    std::ofstream(dir / "p.toml") << "[stimuli.gen]\ncount = 0\n[stimuli.orig]\ncount = 3\n[stimuli.bln]\ncount = 2\n";
  }
  auto r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") + " --seed 5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Orig"), std::string::npos);
  EXPECT_NE(r.output.find("foot skating"), std::string::npos);
  std::ifstream in(dir / "set/manifest.json");
  nlohmann::json m = nlohmann::json::parse(in);
  ASSERT_EQ(m["stimuli"].size(), 5u);
  Motion first = load_motion_npy(dir / ("set/" + m["stimuli"][0]["file"].get<std::string>()));
  EXPECT_EQ(first.frames, 240);
  auto bad = test::run_natlab("stimuli build " + (dir / "missing.toml") + " --out " + (dir / "x"));
  EXPECT_EQ(bad.exit_code, 1);
}

}  // namespace
}  // namespace natlab
