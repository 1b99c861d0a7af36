#pragma once
// Reading a stimulus set folder (written by `natlab stimuli build`): DIR/manifest.json lists
// every stimulus (id, category, file); each motion is loaded fully into memory before the
// session starts, so nothing is read from disk while a stimulus plays.
#include <string>
#include <vector>

#include "experiment/study_app.hpp"

namespace natlab::experiment {

std::vector<StudyStimulus> load_stimulus_set(const std::string& dir);

}  // namespace natlab::experiment
