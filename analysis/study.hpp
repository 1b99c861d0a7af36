#pragma once
// The whole analysis of a naturalness study: an explicit config in, one immutable result out.
// Groups are the levels of StudyConfig::by (category: Gen, Orig, Bln); the unit of observation
// is a single rating, a participant's mean per level, or a stimulus's mean over participants.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/anova.hpp"
#include "analysis/cues.hpp"
#include "analysis/descriptives.hpp"
#include "analysis/mixed_model.hpp"
#include "analysis/nonparametric.hpp"
#include "analysis/ordinal_model.hpp"
#include "analysis/ratings.hpp"
#include "analysis/repeated_measures.hpp"

namespace natlab::analysis {

enum class Unit { rating, participant, stimulus };
const char* to_string(Unit u);
Unit parse_unit(const std::string& s);  // throws natlab::Error

struct StudyConfig {
  std::string by = "category";
  Unit unit = Unit::rating;
  std::vector<std::string> levels;  // order of the levels; empty: sorted as R sorts factor levels
  double conf_level = 0.95;
  // The ordinal mixed model (clmm) on single ratings, after the thesis's analysis (`--mixed`);
  // the scale names rating values nobody used.
  bool ordinal_model = true;
  int scale_min = 1, scale_max = 5;
  // The linear mixed model (lmer) on single ratings (`--mixed`), with by-participant random
  // slopes for the levels (`--random-slopes`).
  bool linear_model = true;
  bool random_slopes = false;
};

// A stimulus's mean over all its ratings (the item figure of the mixed-model section).
struct StimulusMean {
  std::string stimulus;
  std::size_t level = 0;  // index into StudyResults::levels (the level of its first rating)
  long n = 0;
  double mean = 0;
};

struct LevelSummary {
  Descriptives unit;                            // of the unit observations (used by the ANOVA)
  Descriptives ratings;                         // of the raw ratings
  std::vector<std::pair<double, long>> counts;  // rating distribution
};

struct StudyResults {
  StudyConfig config;
  std::vector<std::string> files;
  std::vector<SkippedFile> skipped;
  long n_ratings = 0, n_missing = 0;
  long n_out_of_scale = 0;            // left out with ReadOptions::exclude_out_of_scale
  std::vector<std::string> bad_rows;  // incomplete rows left out, "file:line: why"
  std::size_t n_participants = 0, n_stimuli = 0;
  std::vector<std::string> levels;
  std::vector<LevelSummary> descriptives;
  OneWayAnova anova;
  TukeyHsd tukey;
  RankTest kruskal_wallis;
  // On participant x level means; absent with fewer than 2 complete participants.
  std::optional<RepeatedMeasuresAnova> repeated;
  std::optional<RankTest> friedman;
  std::vector<std::string> excluded_participants;  // lacking some level, left out of the above
  // Per-stimulus mean ratings against the stimulus set's motion cues; absent without a manifest.
  std::optional<CueAnalysis> cues;
  // The stimulus set's check.json (`natlab stimuli check`), which the report shows as it is.
  std::optional<nlohmann::json> stimulus_check;
  // The ordinal mixed model; absent when not asked for or when the data cannot support it (a
  // note names the problem).
  std::optional<OrdinalAnalysis> ordinal;
  // The linear mixed model; absent when not asked for or when the data cannot support it (a note
  // names the problem). stimulus_means: every stimulus, in order of level, then name.
  std::optional<LinearMixedModel> lmm;
  std::vector<StimulusMean> stimulus_means;
  std::vector<std::string> notes;
};

// Throws natlab::Error (an unknown level, fewer than 2 levels, too few observations, ratings
// that do not vary within any level, a manifest that lists none of the rated stimuli). Without `cues` the results say so in a note.
StudyResults analyze_study(const RatingTable& table, const StudyConfig& config,
                           const CueManifest* cues = nullptr);

}  // namespace natlab::analysis
