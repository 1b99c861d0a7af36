#pragma once
// `natlab stimuli check SET`: can the categories of a stimulus set be told apart by simple
// per-clip features (docs/stimulus-check.md)? Every stimulus is measured (motion/clip_features.hpp),
// each pair of categories present (Gen-Orig, Bln-Orig, Gen-Bln) goes through the classifier
// two-sample test (analysis/two_sample_test.hpp) and every feature's own AUC, and the top
// features are said in words. The control runs the same test on two groups of real clips of the
// set's dataset (clean training-split clips against clean test-split clips, through the same
// post-processing as the set's Orig): what "indistinguishable" scores on this data.
//
// The result is JSON (format "natlab-stimulus-check", version 1), written to SET/check.json; the
// report of `natlab analyze --stimuli SET` reads it. Torch- and GL-free.
#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "analysis/two_sample_test.hpp"
#include "motion/motion.hpp"

namespace natlab {

inline constexpr const char* kStimulusCheckFormat = "natlab-stimulus-check";
inline constexpr int kStimulusCheckVersion = 1;

struct StimulusCheckOptions {
  analysis::TwoSampleOptions test;
  std::string dataset;   // the control's dataset; "" = the manifest's, else the default one
  bool control = true;   // false: no control
  int control_min = 15;  // clips per control group: the set's Orig count, within these bounds
  int control_max = 150;
  int top = 5;  // features said in words per pair
};

struct CheckedStimulus {
  std::string id, category;
  Motion motion;
};

// The test of one pair of groups of motions (A against B, "Gen" and "Orig"), as JSON: n, AUC,
// its interval, every feature's univariate AUC and the top features with a sentence each.
nlohmann::json compare_motion_groups(const std::string& name_a, const std::vector<const Motion*>& a,
                                     const std::string& name_b, const std::vector<const Motion*>& b,
                                     const StimulusCheckOptions& options);

// The pairs Gen-Orig, Bln-Orig and Gen-Bln that have at least 2 stimuli on each side.
nlohmann::json compare_categories(const std::vector<CheckedStimulus>& stimuli,
                                  const StimulusCheckOptions& options);

// The control of the set in `set_dir` whose manifest header is `header` (dataset,
// dataset_fingerprint, steps) and that has `n_orig` Orig stimuli: {"status": "done", ...the
// pair's JSON} or {"status": "skipped", "reason": "..."} when the dataset cannot be found or is
// another one. A relative dataset path is tried as given, then inside `set_dir`.
nlohmann::json control_check(const nlohmann::json& header, const std::string& set_dir, int n_orig,
                             const StimulusCheckOptions& options, std::ostream* log = nullptr);

// The whole check of the set in `dir`. Throws natlab::Error naming the file when the manifest or a
// motion cannot be read. `log` gets progress lines (the control's dataset, what was skipped).
nlohmann::json check_stimulus_set(const std::string& dir, const StimulusCheckOptions& options,
                                  std::ostream* log = nullptr);

// DIR/check.json when it exists, is a check of the manifest now in DIR (the same text) and was
// made with these options; otherwise nothing.
std::optional<nlohmann::json> read_current_check(const std::string& dir,
                                                 const StimulusCheckOptions& options);

// A short, stable digest of a manifest's text (FNV-1a, 64 bits, hex): what check.json was made of.
std::string manifest_digest(const std::string& text);

// The terminal summary: one row per pair and the control (n, AUC, interval, top feature), then
// the top features of each pair in words.
std::string check_summary(const nlohmann::json& check);

}  // namespace natlab
