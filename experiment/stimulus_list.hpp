#pragma once
// Loading a stimulus set folder (written by `natlab stimuli build`) for a session: the manifest
// through its one reader (stimuli/stimulus_manifest.hpp), then each motion fully into memory
// before the session starts, so nothing is read from disk while a stimulus plays. Everything the
// session relies on is checked here, before a window opens: the manifest's format, version and
// frame rate, the number of stimuli of each category and every stimulus's length, against what
// the protocol asks for.
#include <string>
#include <vector>

#include "experiment/study_app.hpp"
#include "stimuli/stimulus_manifest.hpp"

namespace natlab::experiment {

std::vector<StudyStimulus> load_stimulus_set(const std::string& dir, const SetExpectations& expect);

// For present = "video": every stimulus's MP4 exists, opens, has one video stream of the
// motion's frame count and frame rate, the same size as the others, and its first frame decodes.
// Throws natlab::Error naming every missing file, or the first bad one.
void check_stimulus_videos(const std::vector<StudyStimulus>& stimuli);

}  // namespace natlab::experiment
