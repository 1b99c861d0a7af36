#pragma once
// `natlab export web`: the online version of a study (docs/online-study.md). From a protocol and
// its rendered stimulus set it writes a self-contained folder that any static web server (or
// JATOS) serves: index.html, the vendored jsPsych 8 files (experiment/web/vendor), natlab's
// trial plugin and schedule (experiment/web/*.js, the lab app's schedule rule ported to the
// browser), the stimulus MP4s and study-config.js, the protocol's session design.
//
// Plain C++: no SDL, no GL, no FFmpeg (MP4s are checked by reading their boxes, mp4_info.hpp),
// so the natlab executable itself runs it. Everything is checked before anything is written;
// the folder is written under a temporary name beside it and renamed at the end, so a failed
// export leaves nothing behind.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace natlab::experiment {

inline constexpr const char* kJsPsychFolder = "jspsych-8.2.3";  // experiment/web/vendor/<this>

struct WebExportOptions {
  std::string protocol;  // the protocol file
  std::string stimuli;   // the stimulus set folder (`natlab stimuli build` + `natlab render`)
  std::string out;       // the site folder to write; must not exist
  std::string target = "static";  // "static" (save_url or download) or "jatos" (also OUT.jzip)
  std::string assets;             // natlab's web files; "" = NATLAB_HOME/experiment/web
};

struct WebExportResult {
  std::string site;  // the folder written
  std::string jzip;  // the JATOS study archive ("" for the static target)
  int stimuli = 0;
  int trials = 0;  // rated trials per participant (stimuli × repetitions)
  int practice = 0;
  double minutes = 0;              // a rough length of one session
  std::uintmax_t bytes = 0;        // size of the site
  std::vector<std::string> notes;  // things the researcher should know (e.g. present = "live")
};

// Where natlab's web files live: NATLAB_HOME/experiment/web.
std::string web_assets_dir();

// The session design as the browser reads it (study-config.js), from a protocol and stimulus set;
// checks both as export does. Exposed for the tests.
nlohmann::json web_study_config(const WebExportOptions& options);

WebExportResult export_web_study(const WebExportOptions& options);

}  // namespace natlab::experiment
