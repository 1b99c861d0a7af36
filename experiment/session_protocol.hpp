#pragma once
// The session part of a study protocol: the [session] table of protocols/*.toml.
// Defaults are the thesis's (SPEC §3). Parsing is strict: an unknown key, a wrong type or an
// impossible value is an error naming the file, line and key.
#include <cstdint>
#include <string>
#include <vector>

#include "core/toml_section.hpp"

namespace natlab::experiment {

struct RatingScale {
  int points = 5;  // ratings 1..points
  std::string low_label = "most likely artificial";
  std::string high_label = "most likely natural";
  std::string question = "How natural was the motion you just saw?";
};

// [session.online]: only the online version of the study (`natlab export web`,
// docs/online-study.md) reads these; the lab app ignores them.
struct OnlineOptions {
  std::string
      completion_url;  // the end screen goes on to this URL (e.g. Prolific's completion link); "": none
  std::string
      save_url;  // the data is POSTed here (static target); "": offered for download at the end
};

struct SessionProtocol {
  int repetitions = 3;      // times each stimulus is rated over the session
  int plays_per_trial = 2;  // plays of the stimulus before the rating scale appears
  RatingScale scale;
  std::vector<std::string> instructions = {
      "In this study you will see short animations of a moving stick figure.\n\n"
      "Some of them are recordings of real people, some are not.\n\n"
      "Press SPACE to continue.",
      "Each animation plays twice. Then rate how natural the motion looked,\n"
      "from 1 (most likely artificial) to 5 (most likely natural),\n"
      "with the number keys or by clicking on the scale.\n\n"
      "Press SPACE to start a few practice trials."};
  int practice_trials = 3;  // drawn from the stimulus set, not written to the ratings table
  int break_every = 45;     // trials between breaks; 0: no breaks
  int inter_trial_interval_ms = 1000;
  int fixation_ms = 500;          // fixation cross before each stimulus; 0: none
  bool confirm_response = false;  // after a choice, Enter (or a second click) confirms it
  // "live": each stimulus drawn frame by frame by the stick-figure renderer; "video": the
  // stimulus set's rendered MP4s (`natlab render`), decoded fully into memory before each trial.
  std::string present = "live";
  std::uint64_t seed = 2017;  // with the participant ID, seeds the participant's schedule
  OnlineOptions online;
  std::string source;  // protocol file it came from

  void validate(const std::string& file) const;
};

// Reads the [session] table of a protocol file; a file without one gets the defaults.
// Keys outside [session] belong to the stimulus part and are not checked here.
SessionProtocol load_session_protocol(const std::string& path);
SessionProtocol parse_session_protocol(const std::string& toml_text, const std::string& source);
SessionProtocol parse_session_protocol(const TomlFile& file);  // a file already parsed

}  // namespace natlab::experiment
