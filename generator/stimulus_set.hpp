#pragma once
// Stimulus sets of the naturalness study (SPEC §3): Gen (model samples), Orig (test-split clips)
// and Bln (frame-by-frame blends of pairs of Orig clips in the representation), decoded to
// global joint positions from one common start (the origin, facing +Z) so that placement and
// heading give no category away.
//
// On disk (format kStimulusSetFormat, version kStimulusSetVersion, stimuli/stimulus_manifest.hpp):
// DIR/<id>.npy (T × 21 × 3 float32, metres, Y up, 60 fps) per stimulus and DIR/manifest.json,
// which the lab app and the online export read through stimuli/stimulus_manifest.hpp.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/output_file.hpp"
#include "motion/dataset.hpp"
#include "motion/naturalness_cues.hpp"
#include "generator/protocol.hpp"
#include "motion/motion.hpp"
#include "stimuli/stimulus_manifest.hpp"

namespace natlab {

class Model;

struct Stimulus {
  std::string id;        // 6 hex digits, random: says nothing about the category
  std::string category;  // "Gen", "Orig" or "Bln"
  Motion motion;
  std::vector<float> representation;  // frames × 66, what was decoded
  nlohmann::json provenance;
  NaturalnessCues cues;
  // null, or what the steps after decoding did ("report": conform, foot_lock, floor) and the
  // cues of the motion as decoded ("cues_decoded").
  nlohmann::json steps;
};

struct StimulusSet {
  std::vector<Stimulus> stimuli;  // in random order
  nlohmann::json header;          // format, version, seed, protocol, dataset, model
  nlohmann::json manifest() const;
  const Stimulus* find(const std::string& id) const;
};

struct StimulusSources {
  const Dataset* dataset = nullptr;
  std::string dataset_path;
  const Model* model = nullptr;  // may be null when the protocol asks for no Gen stimuli
  std::string model_path;
};

// Same protocol, sources and seed → identical set. Orig clips (and so the clips Bln blends) come
// only from test clips that were not padded and show no frozen frames once decoded; each
// records the take and source frames it shows (provenance "source", "frames_60fps" [start, end),
// "padded"). Throws natlab::Error (e.g. when more Orig clips are asked for than the test split
// holds clean clips).
StimulusSet build_stimulus_set(const Protocol& protocol, const StimulusSources& sources,
                               std::uint64_t seed);

// Writes the motion files and manifest.json into `dir`, created if needed, each under a temporary
// name renamed at the end, the manifest last. `dir` must be new or empty; with `force` it may
// hold an earlier stimulus set, which is replaced (its videos go first, then, once the new
// manifest is in place, its motion files that the new set does not have), or other files, which
// stay. Only the files an earlier manifest names are removed, and only inside `dir`: a name that
// is absolute, has "..", or resolves outside `dir` is never followed. No file written may be one
// of `inputs`. Throws natlab::Error.
void write_stimulus_set(const StimulusSet& set, const std::string& dir, bool force = false,
                        const std::vector<output::Input>& inputs = {});

// Per-category medians of the naturalness cues (planted-foot speed, high-frequency share, root
// jitter, bone-length CV), the category's frozen frames (sum) and its spread, as a small table.
std::string describe_cues(const StimulusSet& set);

// The spread of each category: mean_pairwise_distance_mm of its stimuli (NaN below 2 stimuli).
// build_stimulus_set stores it in the header as "spread_mm" (null for NaN).
std::map<std::string, double> category_spread(const StimulusSet& set);

}  // namespace natlab
