// Ratings and motion cues: Pearson and Spearman correlations against R 4.2.2, reading a
// stimulus set's manifest, relating cues to per-stimulus mean ratings, finding the stimulus set
// through the session files.
// The data and R's values are read from tests/data/analysis/cue_correlations_reference.txt,
// printed by cue_correlations.R beside it (the data and the R calls are in the script).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "analysis/correlation.hpp"
#include "analysis/cues.hpp"
#include "analysis/study.hpp"
#include "core/error.hpp"
#include "r_reference.hpp"
#include "test_support.hpp"

namespace {

using namespace natlab::analysis;
using natlab::test::TempDir;

struct Reference {
  std::vector<double> x, y;
  std::vector<double> pearson;   // cor.test(x, y): r, t, df, p
  std::vector<double> spearman;  // cor.test(x, y, method = "spearman", exact = FALSE): rho, p
};

// A block of cue_correlations_reference.txt, its data of n stimuli and R's results.
Reference reference(const std::string& name, std::size_t n) {
  static const auto ref = natlab::test::RReference::read("cue_correlations_reference.txt");
  const auto& b = ref.block(name);
  return {b.values("x", n), b.values("y", n), b.values("pearson", 4), b.values("spearman", 2)};
}

// 15 stimuli (5 Orig, 5 Bln, 5 Gen): planted-foot speed and mean ratings of 4 participants.
Reference planted() { return reference("planted", 15); }

void expect_rel(double got, double want, double rel, const std::string& what) {
  EXPECT_NEAR(got, want, rel * std::abs(want)) << what;
}

TEST(Correlation, PearsonAndSpearmanAsRCorTest) {
  // frozen: ties in x (mostly no frozen frames) and in y; weak: p well above .05, r and rho of
  // opposite signs.
  for (const auto& [name, ref] : {std::pair{"planted", planted()},
                                  {"frozen", reference("frozen", 12)},
                                  {"weak", reference("weak", 10)}}) {
    const Correlation p = pearson(ref.x, ref.y);
    EXPECT_EQ(p.n, ref.x.size()) << name;
    expect_rel(p.r, ref.pearson[0], 1e-12, std::string(name) + " r");
    expect_rel(p.t, ref.pearson[1], 1e-11, std::string(name) + " t");
    EXPECT_EQ(p.df, ref.pearson[2]) << name;
    expect_rel(p.p, ref.pearson[3], 1e-9, std::string(name) + " p");
    const Correlation s = spearman(ref.x, ref.y);
    expect_rel(s.r, ref.spearman[0], 1e-12, std::string(name) + " rho");
    expect_rel(s.p, ref.spearman[1], 1e-9, std::string(name) + " p rho");
  }
}

TEST(Correlation, EdgeCases) {
  // A constant variable: no correlation.
  Correlation c = pearson({1, 2, 3, 4}, {2, 2, 2, 2});
  EXPECT_TRUE(std::isnan(c.r));
  EXPECT_TRUE(std::isnan(c.p));
  c = pearson(std::vector<double>(45, 0.01),
              std::vector<double>(45, 0.0));  // not r = 0 from rounding
  EXPECT_TRUE(std::isnan(c.r));
  std::vector<double> rising(45);
  for (std::size_t i = 0; i < rising.size(); ++i) rising[i] = static_cast<double>(i);
  EXPECT_TRUE(std::isnan(pearson(std::vector<double>(45, 0.01), rising).r));
  // A perfect (monotone) relation: r = 1 exactly, p = 0; rho = 1 for a curved one.
  c = pearson({1, 2, 3, 4, 5}, {3, 5, 7, 9, 11});
  EXPECT_DOUBLE_EQ(c.r, 1.0);
  EXPECT_EQ(c.p, 0.0);
  EXPECT_TRUE(std::isinf(c.t));
  Correlation s = spearman({1, 2, 3, 4, 5}, {1, 4, 9, 16, 100});
  EXPECT_DOUBLE_EQ(s.r, 1.0);
  // Two points: r defined, no test.
  c = pearson({1, 2}, {2, 1});
  EXPECT_DOUBLE_EQ(c.r, -1.0);
  EXPECT_TRUE(std::isnan(c.p));
  EXPECT_THROW(pearson({1, 2, 3}, {1, 2}), natlab::Error);
}

// A manifest of the "planted" data: ids s00..s14, 5 per category, a constant cue, spreads.
nlohmann::json planted_manifest() {
  const Reference ref = planted();
  nlohmann::json m = {
      {"format", "natlab-stimulus-set"}, {"version", 1}, {"stimuli", nlohmann::json::array()}};
  const char* cats[] = {"Orig", "Bln", "Gen"};
  for (std::size_t i = 0; i < ref.x.size(); ++i) {
    char id[32];
    std::snprintf(id, sizeof id, "s%02zu", i);
    m["stimuli"].push_back({{"id", id},
                            {"category", cats[i / 5]},
                            {"file", std::string(id) + ".npy"},
                            {"cues",
                             {{"planted_foot_speed_m_per_s", ref.x[i]},
                              {"frozen_frames", 0},
                              {"mean_jerk_m_per_s3", 300.0 + 100 * ref.y[i]},
                              {"note", "not a number"}}}});
  }
  m["spread_mm"] = {{"Orig", 175.0}, {"Gen", 63.0}, {"Bln", nullptr}};
  return m;
}

// Four participants whose ratings of stimulus i average to planted().y[i].
std::string planted_ratings() {
  const Reference ref = planted();
  const char* cats[] = {"Orig", "Bln", "Gen"};
  std::string tsv = "participant\tstimulus\tcategory\trating\n";
  for (std::size_t i = 0; i < ref.y.size(); ++i) {
    const int base = static_cast<int>(std::floor(ref.y[i])),
              up = static_cast<int>(std::lround((ref.y[i] - base) * 4));
    for (int p = 0; p < 4; ++p) {
      char row[128];
      std::snprintf(row, sizeof row, "sub-%02d\ts%02zu\t%s\t%d\n", p + 1, i, cats[i / 5],
                    base + (p < up ? 1 : 0));
      tsv += row;
    }
  }
  return tsv;
}

void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path) << text;
}

TEST(Cues, RelatesManifestCuesToMeanRatings) {
  TempDir d;
  write(d / "set/manifest.json", planted_manifest().dump(2));
  const CueManifest m = read_cue_manifest(d / "set");
  ASSERT_EQ(m.stimuli.size(), 15u);
  EXPECT_EQ(m.stimuli[0].cues.size(), 3u);  // the string member is not a cue
  EXPECT_EQ(m.spread_mm.size(), 2u);        // null: no spread
  const RatingTable table =
      parse_ratings(planted_ratings() + "sub-01\tzz\tGen\t3\n", "r.tsv", '\t');
  const CueAnalysis a = relate_cues(table, m, {"Orig", "Gen", "Bln"});
  ASSERT_EQ(a.stimuli.size(), 15u);
  EXPECT_EQ(a.unmatched, std::vector<std::string>{"zz"});
  EXPECT_EQ(a.categories, (std::vector<std::string>{"Orig", "Gen", "Bln"}));
  ASSERT_EQ(a.cues.size(), 3u);
  EXPECT_EQ(a.cues[0].name, "planted_foot_speed_m_per_s");  // the known order, not the alphabet
  EXPECT_EQ(a.cues[1].name, "frozen_frames");
  EXPECT_EQ(a.cues[2].name, "mean_jerk_m_per_s3");
  const Reference ref = planted();
  EXPECT_NEAR(a.cues[0].pearson.r, ref.pearson[0], 1e-12);
  EXPECT_NEAR(a.cues[0].pearson.p, ref.pearson[3], 1e-9 * ref.pearson[3]);
  EXPECT_NEAR(a.cues[0].spearman.r, ref.spearman[0], 1e-12);
  EXPECT_TRUE(std::isnan(a.cues[1].pearson.r));  // constant: undefined, never the strongest
  EXPECT_NEAR(a.cues[2].pearson.r, 1.0, 1e-12);  // a linear function of the mean rating
  ASSERT_TRUE(a.strongest.has_value());
  EXPECT_EQ(*a.strongest, 2u);
  // Medians per category, in the category order: Orig 0.011, Gen 0.353, Bln 0.047.
  ASSERT_EQ(a.cues[0].medians.size(), 3u);
  EXPECT_DOUBLE_EQ(a.cues[0].medians[0].second, 0.011);
  EXPECT_DOUBLE_EQ(a.cues[0].medians[1].second, 0.353);
  EXPECT_DOUBLE_EQ(a.cues[0].medians[2].second, 0.047);
  ASSERT_EQ(a.spread_mm.size(), 2u);
  EXPECT_EQ(a.spread_mm[0], (std::pair<std::string, double>{"Orig", 175.0}));
  // A manifest of another study: an error, not an empty section.
  const RatingTable other =
      parse_ratings("participant\tstimulus\tcategory\trating\np\tq\tGen\t3\n", "o.tsv", '\t');
  EXPECT_THROW(relate_cues(other, m, {}), natlab::Error);
}

TEST(Cues, ManifestErrorsNameTheFile) {
  TempDir d;
  EXPECT_THROW_MSG(read_cue_manifest(d / "none"),
                   "cannot open the stimulus set's manifest '" + (d / "none") + "'");
  write(d / "bad/manifest.json", "{\"stimuli\": 3}");
  EXPECT_THROW_MSG(read_cue_manifest(d / "bad"),
                   (d / "bad/manifest.json") +
                       ": no \"stimuli\" array (is this a natlab stimulus set's manifest.json?)");
  write(d / "text/manifest.json", "not json");
  EXPECT_THROW(read_cue_manifest(d / "text"), natlab::Error);
}

TEST(Cues, StimulusSetFoundThroughTheSessionFiles) {
  TempDir d;
  write(d / "stimuli/manifest.json", planted_manifest().dump());
  write(d / "data/sub-01/beh/sub-01_task-naturalness_beh.tsv", planted_ratings());
  // No session file: nothing.
  EXPECT_FALSE(recorded_stimuli_dir({d / "data"}).has_value());
  // A session naming a set that is not here: nothing, and a note.
  write(d / "data/sub-01/beh/sub-01_task-naturalness_run-1_session.json",
        nlohmann::json{{"stimuli_dir", d / "moved"}}.dump());
  std::vector<std::string> notes;
  EXPECT_FALSE(recorded_stimuli_dir({d / "data"}, &notes).has_value());
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("moved"), std::string::npos);
  // An existing one, from the folder or from the TSV itself.
  write(d / "data/sub-01/beh/sub-01_task-naturalness_run-2_session.json",
        nlohmann::json{{"stimuli_dir", d / "stimuli"}}.dump());
  EXPECT_EQ(recorded_stimuli_dir({d / "data"}), d / "stimuli");
  EXPECT_EQ(recorded_stimuli_dir({d / "data/sub-01/beh/sub-01_task-naturalness_beh.tsv"}),
            d / "stimuli");
}

TEST(Cues, StudyWithoutManifestSaysSo) {
  const RatingTable table = parse_ratings(planted_ratings(), "r.tsv", '\t');
  const StudyResults r = analyze_study(table, StudyConfig{});
  EXPECT_FALSE(r.cues.has_value());
  bool noted = false;
  for (const auto& n : r.notes)
    noted = noted || n.find("motion cues is omitted") != std::string::npos;
  EXPECT_TRUE(noted);
}

}  // namespace
