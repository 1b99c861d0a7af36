#pragma once
// Ratings and motion cues: which artefact drove a study's ratings. The cues come from the
// stimulus set's manifest.json (written by `natlab stimuli build`, format "natlab-stimulus-set":
// stimuli[].id, .category, .cues{name: number}, and "spread_mm"{category: number}); the analysis
// reads them as plain JSON and knows nothing of motion. Each cue is related to the stimuli's
// mean ratings (over all their ratings) by Pearson's r and Spearman's rho across stimuli.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/correlation.hpp"
#include "analysis/ratings.hpp"

namespace natlab::analysis {

struct ManifestStimulus {
  std::string id, category;
  std::map<std::string, double> cues;  // the numeric members of "cues"
};

struct CueManifest {
  std::string dir;   // the stimulus-set folder
  std::string path;  // its manifest.json
  std::vector<ManifestStimulus> stimuli;
  std::map<std::string, double> spread_mm;  // categories with a number in "spread_mm"
};

// Reads DIR/manifest.json (or DIR itself when it names a file). Throws natlab::Error naming the
// file when it is missing, is not JSON, or has no "stimuli" array with ids.
CueManifest read_cue_manifest(const std::string& dir);

// The stimulus-set folder that the study app's session files (*_session.json, member
// "stimuli_dir") under the inputs name, when it exists here with a manifest.json; a relative
// path is tried as given and then relative to the input folder. Inputs that are files are
// looked up in their own folder. `notes` gets a line when sessions name a set that is absent
// here or name several sets.
std::optional<std::string> recorded_stimuli_dir(const std::vector<std::string>& inputs,
                                                std::vector<std::string>* notes = nullptr);

// A human-readable name for a manifest cue key ("planted_foot_speed_m_per_s" -> "Planted-foot
// speed (m/s)"); unknown keys come back unchanged.
std::string cue_label(const std::string& key);

struct CueRelation {
  std::string name, label;
  Correlation pearson, spearman;                        // cue vs mean rating across stimuli
  std::vector<std::pair<std::string, double>> medians;  // per category (CueAnalysis::categories)
};

struct RatedStimulus {
  std::string id, category;
  long n_ratings = 0;
  double mean_rating = 0;
  std::map<std::string, double> cues;
};

struct CueAnalysis {
  std::string stimuli_dir, manifest_path;
  std::vector<std::string>
      categories;  // the study's level order where it names them, then the rest sorted
  std::vector<RatedStimulus> stimuli;  // rated stimuli found in the manifest, sorted by id
  std::vector<CueRelation> cues;       // known cues first (see cue_label), then the rest by name
  std::vector<std::pair<std::string, double>> spread_mm;  // per category, where the manifest has it
  std::vector<std::string> unmatched;    // rated stimulus ids the manifest does not list
  std::optional<std::size_t> strongest;  // index into cues of the largest |r| (finite r only)
};

// Throws natlab::Error when no rated stimulus is in the manifest.
CueAnalysis relate_cues(const RatingTable& table, const CueManifest& manifest,
                        const std::vector<std::string>& level_order = {});

}  // namespace natlab::analysis
