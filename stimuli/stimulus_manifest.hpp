#pragma once
// A stimulus set's manifest, DIR/manifest.json: written by `natlab stimuli build`
// (generator/stimulus_set.cpp), read by the lab app (experiment/stimulus_list.cpp) and the online
// export (experiment/web_export.cpp). One format name, one version and one reader, so writer and
// readers agree on what a set is.
//
// Format "natlab-stimulus-set", version 1 (docs/protocol.md): a header (fps, seed, protocol,
// dataset, model, counts, spread_mm, ...) and "stimuli", one entry per stimulus: id, category,
// file (its motion, .npy), video (.mp4), frames, provenance, cues. Plain JSON, no GL or FFmpeg, so
// natlab's own executable (export web) reads it.
#include <algorithm>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/output_file.hpp"

namespace natlab {

// The string itself is core's (core/output_file.hpp): the output-folder guard, which sits below
// stimuli/, must recognise a stimulus set so that no command writes over one.
inline constexpr const char* kStimulusSetFormat = output::kStimulusSetFormat;
inline constexpr int kStimulusSetVersion = 1;

// The three categories of a naturalness stimulus set (SPEC §3), in the order messages name them.
inline constexpr const char* kCategories[] = {"Gen", "Orig", "Bln"};

inline bool is_category(const std::string& name) {
  return std::find(std::begin(kCategories), std::end(kCategories), name) != std::end(kCategories);
}

// "15 Gen, 15 Orig, 15 Bln" (0 for a category the map lacks).
std::string counts_text(const std::map<std::string, int>& counts);

// One entry of "stimuli". File names are as the manifest gives them, checked to lie inside the
// set's folder.
struct ManifestStimulus {
  std::string id;        // letters, digits, - and _ (it names files of the online study)
  std::string category;  // Gen, Orig or Bln
  std::string file;      // the motion (.npy)
  std::string video;     // the rendered video (.mp4), which may not exist yet
  int frames = 0;
};

struct StimulusManifest {
  std::string dir;   // the set's folder
  std::string path;  // DIR/manifest.json
  std::string text;  // the file as read (the online export derives its JATOS ids from it)
  double fps = 0;
  nlohmann::json header;  // every member but "stimuli"
  std::vector<ManifestStimulus> stimuli;

  std::string file_path(const ManifestStimulus& s) const;   // DIR/file
  std::string video_path(const ManifestStimulus& s) const;  // DIR/video
  std::map<std::string, int> counts() const;                // stimuli per category
};

// Reads and checks DIR/manifest.json: format, version, fps, and every entry's fields (types, a
// known category, ids given once, files inside DIR); it does not open the motion or video files.
// `protocol`, when given, goes into the advice to rebuild the set. Throws natlab::Error of the form
// "DIR/manifest.json: stimuli[3].category: 'Foo' is not a category (Gen, Orig or Bln)".
StimulusManifest read_stimulus_manifest(const std::string& dir, const std::string& protocol = "");

// What a protocol's [stimuli] part asks of the set it is run with.
struct SetExpectations {
  std::string protocol_path;          // named in messages
  int frames = 240;                   // [stimuli] frames: every stimulus's length
  int fps = 60;                       // [stimuli] fps: the manifest's frame rate
  std::map<std::string, int> counts;  // category → [stimuli.<category>] count
  std::string command = "run";        // what the user does with the set ("run", "export")
};

// Throws natlab::Error when the set is not the one the protocol describes: its frame rate, the
// frames of a stimulus, or the number of stimuli of a category.
void check_set_matches(const StimulusManifest& set, const SetExpectations& expect);

}  // namespace natlab
