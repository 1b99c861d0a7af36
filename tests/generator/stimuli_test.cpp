// Stimulus sets and the protocol file: counts and provenance in the manifest, Bln equals the
// blend of its sources, reproducibility, protocol errors with file:line:key, too many Orig,
// Orig only from clean (unpadded, never frozen) clips, the cue summary and the category spread.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <vector>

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

// What build_stimulus_set accepts as an Orig clip: not padded, no frozen frames once decoded.
bool is_clean(const Dataset& ds, int clip) {
  if (ds.provenance[static_cast<std::size_t>(clip)].padded) return false;
  return count_frozen_frames(decode_motion(ds.clip(clip), ds.window, ds.fps, RootState{})) == 0;
}

// A small dataset: the first `test` clean test clips of the default dataset and 2 training clips.
Dataset small_dataset(int test) {
  const Dataset& full = dataset();
  Dataset ds;
  ds.window = full.window;
  ds.dims = full.dims;
  ds.fps = full.fps;
  ds.label_names = full.label_names;
  ds.sources = full.sources;
  ds.mean = full.mean;
  ds.std = full.std;
  auto add = [&](int i) {
    const float* c = full.clip(i);
    ds.clips.insert(ds.clips.end(), c, c + full.clip_floats());
    ds.labels.push_back(full.labels[static_cast<std::size_t>(i)]);
    ds.is_test.push_back(full.is_test[static_cast<std::size_t>(i)]);
    for (int k = 0; k < 3; ++k)
      ds.origins.push_back(
          full.origins[static_cast<std::size_t>(i) * 3 + static_cast<std::size_t>(k)]);
    ds.provenance.push_back(full.provenance[static_cast<std::size_t>(i)]);
  };
  for (int i : full.indices(true))
    if (test > 0 && is_clean(full, i)) {
      add(i);
      --test;
    }
  int train = 2;
  for (int i : full.indices(false))
    if (train-- > 0) add(i);
  return ds;
}

std::string error_of(const std::string& text) {
  std::string message = test::thrown_message([&] { parse_protocol(text, "study.toml"); });
  return message == "(no error)" ? "no error" : message;
}

TEST(Protocol, ThesisProtocolHasNoStepsAfterDecoding) {
  Protocol t = load_protocol(paths::home() + "/protocols/thesis.toml");
  EXPECT_EQ(t.stimuli.steps().to_json(), StimulusSteps::thesis().to_json());
  EXPECT_EQ(t.stimuli.gen_sampling, "prior");
  Protocol p = load_protocol(paths::home() + "/protocols/naturalness.toml");
  EXPECT_TRUE(p.stimuli.conform.enabled);
  EXPECT_TRUE(p.stimuli.floor.enabled);
  EXPECT_TRUE(p.stimuli.foot_lock);
  EXPECT_EQ(error_of("[stimuli.conform]\nmethod = \"bend\"\n"),
            "study.toml:2: stimuli.conform.method: must be one of ik, rescale, not 'bend'");
  EXPECT_EQ(error_of("[stimuli.conform]\ncategories = [\"Gen\", \"Fake\"]\n"),
            "study.toml:2: stimuli.conform.categories: 'Fake' is not a category (expected Gen, "
            "Orig, Bln)");
  EXPECT_EQ(error_of("[stimuli.floor]\nheigth = 0.04\n"),
            "study.toml:2: stimuli.floor.heigth: unknown key (did you mean 'height'?)");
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
  EXPECT_EQ(error_of("[render]\nwidth = 1280\nbone_widht = 3\n"),
            "study.toml:3: render.bone_widht: unknown key (did you mean 'bone_width'?)");
  EXPECT_EQ(error_of("[stimuli.orig]\ncount = \"15\"\n"),
            "study.toml:2: stimuli.orig.count: expected an integer");
  EXPECT_EQ(error_of("\n[render.camera]\nfollow = \"head\"\n"),
            "study.toml:3: render.camera.follow: must be one of root, fixed, not 'head'");
  EXPECT_EQ(error_of("[render]\nheight = 721\n"),
            "study.toml:2: render.height: must be even (yuv420p video), not 721");
  EXPECT_EQ(error_of("[stimuli.bln]\nweight = 1.5\n"),
            "study.toml:2: stimuli.bln.weight: must be in [0, 1], not 1.5");
  EXPECT_EQ(
      error_of("[render]\nfigure = \"white\"\n").rfind("study.toml:2: render.figure: colour", 0),
      0u);
  EXPECT_EQ(error_of("stimuli = 3\n"), "study.toml:1: stimuli: expected a table [stimuli]");
  EXPECT_EQ(error_of("[render]\nshadow = 1\n"),
            "study.toml:2: render.shadow: expected true or false");
  // The renderer's own range, with the protocol's line (the two can no longer disagree).
  EXPECT_EQ(error_of("[render]\nwidth = 1280\nbone_width = 250\n"),
            "study.toml:3: render.bone_width: must be in (0, 200], not 250");
  EXPECT_EQ(error_of("[render]\ncrf = 60\n"), "study.toml:2: render.crf: must be 0..51, not 60");
  EXPECT_EQ(error_of("[render.camera]\n\nfov = 0.5\n"),
            "study.toml:3: render.camera.fov: must be in [1, 150], not 0.5");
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
      ASSERT_EQ(s.provenance["frames_60fps"].size(), 2u);
      const ClipProvenance& pr = dataset().provenance[static_cast<std::size_t>(clip)];
      EXPECT_EQ(s.provenance["source"], dataset().sources[static_cast<std::size_t>(pr.source)]);
      EXPECT_EQ(s.provenance["frames_60fps"][0], pr.start);
      EXPECT_EQ(s.provenance["frames_60fps"][1], pr.end);
      EXPECT_EQ(s.provenance["padded"], false);
      EXPECT_FALSE(pr.padded);
      EXPECT_EQ(s.cues.frozen_frames, 0);
      EXPECT_LT(s.cues.bone_length_cv, 0.01);  // captured skeletons are rigid
    } else {
      ++bln;
      EXPECT_EQ(s.category, "Bln");
      EXPECT_EQ(set.find(s.provenance["a"])->category, "Orig");
      EXPECT_EQ(set.find(s.provenance["b"])->category, "Orig");
      EXPECT_NE(s.provenance["a"], s.provenance["b"]);
      ASSERT_EQ(s.provenance["sources"].size(), 2u);
      for (int k = 0; k < 2; ++k) {
        const auto& src = s.provenance["sources"][static_cast<std::size_t>(k)];
        const Stimulus* o = set.find(s.provenance[k == 0 ? "a" : "b"]);
        EXPECT_EQ(src["clip"], s.provenance["clips"][static_cast<std::size_t>(k)]);
        EXPECT_EQ(src["source"], o->provenance["source"]);
        EXPECT_EQ(src["frames_60fps"], o->provenance["frames_60fps"]);
        EXPECT_EQ(src["padded"], false);
      }
    }
  }
  EXPECT_EQ(orig, 6);
  EXPECT_EQ(bln, 4);
  EXPECT_EQ(ids.size(), 10u);
  nlohmann::json m = set.manifest();
  EXPECT_EQ(m["format"], "natlab-stimulus-set");
  EXPECT_EQ(m["version"], 1);
  EXPECT_EQ(m["stimuli"].size(), 10u);
  for (const char* key : {"planted_foot_speed_m_per_s", "high_frequency_share",
                          "root_jitter_m_per_s2", "bone_length_cv", "frozen_frames"})
    EXPECT_TRUE(m["stimuli"][0]["cues"].contains(key)) << key;
  ASSERT_TRUE(m.contains("spread_mm"));
  EXPECT_GT(m["spread_mm"]["Orig"].get<double>(),
            20.0);  // distinct real clips differ by centimetres
  EXPECT_GT(m["spread_mm"]["Bln"].get<double>(), 0.0);
  std::vector<const Motion*> origs;
  for (const auto& s : set.stimuli)
    if (s.category == "Orig") origs.push_back(&s.motion);
  EXPECT_DOUBLE_EQ(m["spread_mm"]["Orig"].get<double>(), mean_pairwise_distance_mm(origs));
}

TEST(StimulusSet, BlnIsTheBlendOfItsSourcesDecoded) {
  StimulusSet set = build_stimulus_set(no_gen(4, 3), {&dataset(), "d", nullptr, ""}, 3);
  for (const auto& s : set.stimuli) {
    if (s.category != "Bln") continue;
    const float* a = dataset().clip(s.provenance["clips"][0]);
    const float* b = dataset().clip(s.provenance["clips"][1]);
    std::vector<float> blend(dataset().clip_floats());
    for (std::size_t i = 0; i < blend.size(); ++i) blend[i] = 0.5f * a[i] + 0.5f * b[i];
    // Decoded, then the steps every stimulus goes through (conform, floor: the defaults).
    Motion expected = prepare_stimulus_motion(decode_motion(blend.data(), 240, 60.0, RootState{}),
                                              no_gen().stimuli.steps(), "Bln")
                          .motion;
    ASSERT_EQ(expected.xyz.size(), s.motion.xyz.size());
    for (std::size_t i = 0; i < expected.xyz.size(); ++i)
      ASSERT_FLOAT_EQ(expected.xyz[i], s.motion.xyz[i]) << i;
  }
}

TEST(StimulusSet, SameSeedSameSetOtherSeedOtherSet) {
  StimulusSources src{&dataset(), "d", nullptr, ""};
  StimulusSet a = build_stimulus_set(no_gen(), src, 11), b = build_stimulus_set(no_gen(), src, 11),
              c = build_stimulus_set(no_gen(), src, 12);
  EXPECT_EQ(a.manifest().dump(), b.manifest().dump());
  for (std::size_t i = 0; i < a.stimuli.size(); ++i)
    EXPECT_EQ(a.stimuli[i].motion.xyz, b.stimuli[i].motion.xyz);
  EXPECT_NE(a.manifest().dump(), c.manifest().dump());
}

TEST(StimulusSet, TooManyOrigSaysHowManyThereAre) {
  const int test_clips = static_cast<int>(dataset().indices(true).size());
  int clean = 0;
  for (int i : dataset().indices(true)) clean += is_clean(dataset(), i);
  ASSERT_GT(clean, 15);  // enough for the thesis study
  try {
    build_stimulus_set(no_gen(clean + 1, 0), {&dataset(), "d", nullptr, ""}, 1);
    FAIL();
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("asked for " + std::to_string(clean + 1) + " Orig clips"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("has only " + std::to_string(clean) + " clean clips"), std::string::npos)
        << what;
    EXPECT_NE(what.find("of " + std::to_string(test_clips) + " test clips"), std::string::npos)
        << what;
  }
  Protocol p = no_gen(2, 0);
  p.stimuli.orig_classes = {"no-such-class"};
  EXPECT_THROW(build_stimulus_set(p, {&dataset(), "d", nullptr, ""}, 1), Error);
  Protocol g = no_gen(2, 0);
  g.stimuli.gen = 3;
  EXPECT_THROW(build_stimulus_set(g, {&dataset(), "d", nullptr, ""}, 1), Error);  // no model given
}

TEST(StimulusSet, OrigNeverShowsPaddedOrFrozenFrames) {
  Dataset ds = small_dataset(10);
  std::vector<int> test = ds.indices(true);
  ASSERT_EQ(test.size(), 10u);
  // Two test clips are marked padded; a third holds its pose for its first 31 frames (zero
  // velocities, the body-local pose of frame 30), as padding with repeated frames does.
  ds.provenance[static_cast<std::size_t>(test[1])].padded = true;
  ds.provenance[static_cast<std::size_t>(test[4])].padded = true;
  float* frozen = ds.clips.data() + static_cast<std::size_t>(test[7]) * ds.clip_floats();
  for (int f = 0; f < 30; ++f)
    for (int k = 0; k < ds.dims; ++k)
      frozen[static_cast<std::size_t>(f * ds.dims + k)] =
          k < 63 ? frozen[static_cast<std::size_t>(30 * ds.dims + k)] : 0.0f;
  EXPECT_EQ(measure_cues(decode_motion(frozen, ds.window, ds.fps, RootState{})).frozen_frames, 31);
  const std::set<int> excluded{test[1], test[4], test[7]};
  // All 7 clean clips, blended in 6 pairs: none of the excluded three appears anywhere.
  StimulusSet set = build_stimulus_set(no_gen(7, 6), {&ds, "small", nullptr, ""}, 3);
  std::set<int> shown;
  for (const auto& s : set.stimuli) {
    if (s.category == "Orig") {
      shown.insert(s.provenance["clip"].get<int>());
      EXPECT_EQ(s.cues.frozen_frames, 0);
      EXPECT_EQ(s.provenance["padded"], false);
    } else {
      for (const auto& c : s.provenance["clips"]) EXPECT_FALSE(excluded.count(c.get<int>())) << c;
      for (const auto& c : s.provenance["sources"]) EXPECT_EQ(c["padded"], false);
    }
  }
  EXPECT_EQ(shown.size(), 7u);
  for (int i : excluded) EXPECT_FALSE(shown.count(i)) << i;
  // One more than there are clean clips: the error says how many were asked and how many exist.
  try {
    build_stimulus_set(no_gen(8, 0), {&ds, "small", nullptr, ""}, 3);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "asked for 8 Orig clips but the dataset's test split has only 7 clean clips (not "
              "padded, no frozen frames), of 10 test clips");
  }
}

TEST(StimulusSet, DescribeCuesPrintsMediansFrozenFramesAndSpread) {
  StimulusSet set = build_stimulus_set(no_gen(5, 3), {&dataset(), "d", nullptr, ""}, 9);
  const std::string text = describe_cues(set);
  for (const char* word : {"planted foot m/s", ">8 Hz share", "root jitter", "bone length CV",
                           "frozen frames", "spread mm", "Orig", "Bln"})
    EXPECT_NE(text.find(word), std::string::npos) << word << "\n" << text;
  EXPECT_EQ(text.find("Gen"), std::string::npos) << text;  // no Gen stimuli, no row
  auto spread = category_spread(set);
  EXPECT_EQ(spread.size(), 2u);
  EXPECT_GT(spread["Orig"], 0.0);
  EXPECT_GT(spread["Bln"], 0.0);
  StimulusSet one = build_stimulus_set(no_gen(1, 0), {&dataset(), "d", nullptr, ""}, 9);
  EXPECT_TRUE(one.manifest()["spread_mm"]["Orig"].is_null());  // one stimulus has no spread
}

TEST(StimulusSet, CuesSeeSlidingFeetAndStretchingBones) {
  Motion m(60.0, 60, 21);
  for (int f = 0; f < 60; ++f)
    for (int j = 0; j < 21; ++j)
      m.set(f, j, {0.5 * f / 60.0, j == joint::LeftFoot ? 0.0 : 0.05 * j + 0.02, 0});
  NaturalnessCues c = measure_cues(m);
  EXPECT_NEAR(c.planted_foot_speed, 0.5, 1e-5);  // every foot joint slides at 0.5 m/s on the floor
  EXPECT_NEAR(c.mean_jerk, 0.0, 0.05);           // float32 rounding, amplified by fps³
  for (int f = 0; f < 60; ++f) m.set(f, joint::Head, {0.5 * f / 60.0, 0.6 + 0.2 * (f % 2), 0});
  EXPECT_GT(measure_cues(m).bone_length_cv_max, 0.1);
}

TEST(StimulusSet, CliBuildsWritesMotionFilesAndPrintsMedians) {
  test::TempDir dir;
  {
    std::ofstream(dir / "p.toml")
        << "[stimuli.gen]\ncount = 0\n[stimuli.orig]\ncount = 3\n[stimuli.bln]\ncount = 2\n";
  }
  auto r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") +
                            " --seed 5");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("Orig"), std::string::npos);
  EXPECT_NE(r.output.find("planted foot m/s"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("spread mm"), std::string::npos) << r.output;
  std::ifstream in(dir / "set/manifest.json");
  nlohmann::json m = nlohmann::json::parse(in);
  ASSERT_EQ(m["stimuli"].size(), 5u);
  Motion first = load_motion_npy(dir / ("set/" + m["stimuli"][0]["file"].get<std::string>()));
  EXPECT_EQ(first.frames, 240);
  auto bad = test::run_natlab("stimuli build " + (dir / "missing.toml") + " --out " + (dir / "x"));
  EXPECT_EQ(bad.exit_code, 1);
}

// Foot lock, off unless a protocol asks (the shipped one does); on, applied to every stimulus and
// recorded in the manifest.
TEST(Protocol, FootLockIsOffByDefaultTrueOrATable) {
  EXPECT_FALSE(parse_protocol("", "p.toml").stimuli.foot_lock);
  EXPECT_TRUE(load_protocol(paths::home() + "/protocols/naturalness.toml").stimuli.foot_lock);
  // The shipped protocol samples where the training clips encode, with the Orig set's content.
  EXPECT_EQ(load_protocol(paths::home() + "/protocols/naturalness.toml").stimuli.gen_sampling,
            "mixture");
  EXPECT_EQ(load_protocol(paths::home() + "/protocols/naturalness.toml").stimuli.gen_match, "orig");
  EXPECT_EQ(
      parse_protocol("[stimuli.gen]\nsampling = \"aggregate\"\n", "p.toml").stimuli.gen_sampling,
      "aggregate");
  EXPECT_TRUE(parse_protocol("[stimuli]\nfoot_lock = true\n", "p.toml").stimuli.foot_lock);
  Protocol t = parse_protocol("[stimuli.foot_lock]\ncontact_speed = 0.8\nroot_correction = false\n",
                              "p.toml");
  EXPECT_TRUE(t.stimuli.foot_lock);
  EXPECT_DOUBLE_EQ(t.stimuli.foot_lock_options.contact_speed, 0.8);
  EXPECT_FALSE(t.stimuli.foot_lock_options.root_correction);
  EXPECT_EQ(t.stimuli.foot_lock_options.blend_frames, FootLockOptions{}.blend_frames);
  EXPECT_FALSE(
      parse_protocol("[stimuli.foot_lock]\nenabled = false\n", "p.toml").stimuli.foot_lock);
  EXPECT_EQ(error_of("[stimuli]\nfoot_lock = 1\n"),
            "study.toml:2: stimuli.foot_lock: expected true, false or a table [stimuli.foot_lock]");
  EXPECT_EQ(error_of("[stimuli.foot_lock]\nblend = 3\n"),
            "study.toml:2: stimuli.foot_lock.blend: unknown key (did you mean 'blend_frames'?)");
  EXPECT_EQ(error_of("[stimuli.foot_lock]\ncontact_speed = 0\n"),
            "study.toml:2: stimuli.foot_lock.contact_speed: must be in (0, 100], not 0");
}

TEST(StimulusSet, EveryStimulusGoesThroughTheSameStepsAndTheyAreRecorded) {
  test::TempDir dir;
  {
    std::ofstream(dir / "p.toml") << "[stimuli]\nfoot_lock = true\n[stimuli.gen]\ncount = "
                                     "4\n[stimuli.orig]\ncount = 3\n[stimuli.bln]\ncount = 2\n";
  }
  auto r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") +
                            " --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir / "set/manifest.json");
  nlohmann::json m = nlohmann::json::parse(in);
  const StimulusSteps steps = StimulusSteps::from_manifest(m);
  EXPECT_TRUE(steps.foot_lock);
  EXPECT_EQ(steps.foot_lock_options.to_json(), FootLockOptions{}.to_json());
  EXPECT_TRUE(steps.conform.enabled);
  EXPECT_TRUE(steps.floor.enabled);
  ASSERT_EQ(m["stimuli"].size(), 9u);
  std::vector<double> gen_before, gen_after;
  for (const auto& s : m["stimuli"]) {
    const nlohmann::json& report = s.at("steps").at("report");
    EXPECT_TRUE(report.at("foot_lock").contains("mean_correction_m")) << s["id"];
    EXPECT_LT(report.at("conform").at("max_bone_error_after").get<double>(), 1e-4) << s["id"];
    const double before = s["steps"]["cues_decoded"]["planted_foot_speed_m_per_s"],
                 after = s["cues"]["planted_foot_speed_m_per_s"];
    EXPECT_LT(s["cues"]["bone_length_cv_max"].get<double>(), 1e-4) << s["id"];
    if (s["category"] == "Gen") gen_before.push_back(before), gen_after.push_back(after);
    // One floor: the lowest foot joint of every stimulus at the floor height, none below it.
    const Motion motion = load_motion_npy((dir / "set") + "/" + s["file"].get<std::string>());
    EXPECT_NEAR(lowest_foot_height(motion), FloorOptions{}.height, 1e-6) << s["id"];
  }
  ASSERT_EQ(gen_before.size(), 4u);
  double sum_before = 0, sum_after = 0;
  for (std::size_t i = 0; i < gen_before.size(); ++i)
    sum_before += gen_before[i], sum_after += gen_after[i];
  EXPECT_LE(sum_after, sum_before);
  // Off: the thesis's steps recorded as such, no stimulus carries a report.
  Protocol thesis = no_gen(3, 2);
  thesis.stimuli.conform.enabled = false;
  thesis.stimuli.floor.enabled = false;
  StimulusSet off = build_stimulus_set(thesis, {&dataset(), "d", nullptr, ""}, 3);
  nlohmann::json mo = off.manifest();
  EXPECT_EQ(StimulusSteps::from_manifest(mo).to_json(), StimulusSteps::thesis().to_json());
  for (const auto& s : mo["stimuli"]) EXPECT_FALSE(s.contains("steps"));
}

// ---- Outputs never destroy inputs

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

TEST(StimulusSet, CliNeedsForceForASetOrAFolderThatIsNotEmpty) {
  test::TempDir dir;
  std::ofstream(dir / "p.toml")
      << "[stimuli.gen]\ncount = 0\n[stimuli.orig]\ncount = 3\n[stimuli.bln]\ncount = 2\n";
  std::filesystem::create_directory(dir / "other");
  std::ofstream(dir / "other/notes.txt") << "mine";
  auto r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "other"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + (dir / "other") +
                          " is not empty; choose an empty or new folder, or pass "
                          "--force to write into it"),
            std::string::npos)
      << r.output;
  ASSERT_EQ(test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") +
                             " --seed 5")
                .exit_code,
            0);
  const std::string manifest = slurp(dir / "set/manifest.json");
  r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") +
                       " --seed 6");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + (dir / "set") +
                          " holds a stimulus set; pass --force to replace it"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(slurp(dir / "set/manifest.json"), manifest);
  r = test::run_natlab("stimuli build " + (dir / "p.toml") + " --out " + (dir / "set") +
                       " --seed 6 --force");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(slurp(dir / "set/manifest.json"), manifest);
  // Its own copy of the protocol may be the protocol it is rebuilt from.
  r = test::run_natlab("stimuli build " + (dir / "set/protocol.toml") + " --out " + (dir / "set") +
                       " --seed 7 --force");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(slurp(dir / "set/protocol.toml"), slurp(dir / "p.toml"));
  std::size_t npy = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "set"))
    npy += e.path().extension() == ".npy";
  EXPECT_EQ(npy, 5u);  // the earlier sets' files went
}

TEST(StimulusSet, RebuildRemovesOnlyTheFilesItMadeInsideItsFolder) {
  namespace fs = std::filesystem;
  test::TempDir dir;
  const Dataset ds = small_dataset(4);
  const StimulusSources src{&ds, "small.npz", nullptr, ""};
  const std::string out = dir / "set";
  write_stimulus_set(build_stimulus_set(no_gen(3, 1), src, 1), out);
  EXPECT_THROW_MSG(write_stimulus_set(build_stimulus_set(no_gen(3, 1), src, 2), out),
                   "--out " + out +
                       " holds a stimulus set; pass --force to replace it (only the files its "
                       "manifest names are removed)");
  // A tampered manifest names files outside the folder, a link out of it and a file it did not make.
  fs::create_directories(dir / "outside");
  for (const char* f : {"outside/victim.npy", "outside/victim.mp4", "outside/linked.npy"})
    std::ofstream(dir / f) << "precious";
  fs::create_directory_symlink(dir / "outside", dir / "set/escape");
  std::ofstream(dir / "set/notes.txt") << "mine";
  nlohmann::json m = nlohmann::json::parse(slurp(out + "/manifest.json"));
  const std::string kept =
      m["stimuli"][3]["file"];  // a real file of the set that the tampered manifest no longer names
  m["stimuli"][0]["file"] = dir / "outside/victim.npy";
  m["stimuli"][0]["video"] = "../outside/victim.mp4";
  m["stimuli"][1]["file"] = "escape/linked.npy";
  m["stimuli"][2]["file"] = "notes.txt";
  m["stimuli"][3]["file"] = "sub/../../outside/victim.npy";
  std::ofstream(out + "/manifest.json") << m.dump();
  const std::string own = m["stimuli"][1]["video"];
  std::ofstream(out + "/" + own) << "a video of the earlier set";
  StimulusSet next = build_stimulus_set(no_gen(3, 1), src, 2);
  write_stimulus_set(next, out, /*force=*/true);
  for (const char* f : {"outside/victim.npy", "outside/victim.mp4", "outside/linked.npy"})
    EXPECT_EQ(slurp(dir / f), "precious") << f;
  EXPECT_EQ(slurp(dir / "set/notes.txt"), "mine");
  EXPECT_TRUE(fs::exists(out + "/" + kept));
  EXPECT_FALSE(
      fs::exists(out + "/" + own));  // the earlier set's video: named by its manifest, inside
  for (const auto& s : next.stimuli) EXPECT_TRUE(fs::exists(out + "/" + s.id + ".npy"));
  EXPECT_EQ(nlohmann::json::parse(slurp(out + "/manifest.json"))["stimuli"].size(), 4u);
}

TEST(StimulusSet, FigureAndRenderNeverReplaceTheirInputs) {
  namespace fs = std::filesystem;
  test::TempDir dir;
  Motion m = decode_motion(dataset().clip(0), dataset().window, dataset().fps, RootState{});
  fs::create_directory(dir / "motions");
  save_motion_npy(dir / "motions/a.npy", m);
  const std::string motion = slurp(dir / "motions/a.npy");
  fs::create_symlink(dir / "motions/a.npy", dir / "a.png");  // a figure "file" that is the motion
  auto r = test::run_natlab("figure " + (dir / "motions/a.npy") + " --out " + (dir / "a.png"));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: --out " + (dir / "a.png") + " is the motion input"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(slurp(dir / "motions/a.npy"), motion);
  fs::create_directory(dir / "motions/a.png");  // where render's still would go
  r = test::run_natlab("render " + (dir / "motions") + " --format png");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: the still " + (dir / "motions/a.png") +
                          " exists and is a folder"),
            std::string::npos)
      << r.output;
  r = test::run_natlab("figure " + (dir / "motions/a.npy") + " --poses 3 --out " + (dir / "f.svg"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const auto& e : fs::directory_iterator(dir.path))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos);
}

}  // namespace
}  // namespace natlab
