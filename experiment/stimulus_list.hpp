#pragma once
// Reading a stimulus set folder (written by `natlab stimuli build`): DIR/manifest.json lists
// every stimulus (id, category, file); each motion is loaded fully into memory before the
// session starts, so nothing is read from disk while a stimulus plays. Everything the session
// relies on is checked here, before a window opens: the manifest's format, version and frame
// rate, the number of stimuli of each category and every stimulus's length, against what the
// protocol asks for.
#include <map>
#include <string>
#include <vector>

#include "experiment/study_app.hpp"

namespace natlab::experiment {

inline constexpr int kStimulusSetVersion =
    1;  // the manifest version `run` reads (generator/stimulus_set.hpp)

// What the protocol's [stimuli] part asks of the set.
struct SetExpectations {
  std::string protocol_path;          // named in messages
  int frames = 240;                   // [stimuli] frames: every stimulus's length
  int fps = 60;                       // [stimuli] fps: the manifest's frame rate
  std::map<std::string, int> counts;  // category → [stimuli.<category>] count (Gen, Orig, Bln)
};

std::vector<StudyStimulus> load_stimulus_set(const std::string& dir, const SetExpectations& expect);

// For present = "video": every stimulus's MP4 exists, opens, has one video stream of the
// motion's frame count and frame rate, the same size as the others, and its first frame decodes.
// Throws natlab::Error naming every missing file, or the first bad one.
void check_stimulus_videos(const std::vector<StudyStimulus>& stimuli);

}  // namespace natlab::experiment
