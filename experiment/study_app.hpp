#pragma once
// The study app: a full-screen SDL2 OpenGL window that runs instructions → practice → trials
// → breaks → end screen, draws each stimulus live with the shared StickFigureRenderer, maps
// motion frames to display refreshes by time, collects ratings by keyboard or mouse, and
// writes every confirmed rating to disk (fsync) before the next trial starts.
#include <cstdint>
#include <string>
#include <vector>

#include "experiment/session_plan.hpp"
#include "experiment/session_protocol.hpp"
#include "motion/motion.hpp"
#include "stimuli/render.hpp"
#include "stimuli/video.hpp"

namespace natlab::experiment {

struct StudyStimulus {
  std::string id, category;
  Motion motion;      // global joint positions, 60 fps
  std::string video;  // the rendered MP4 beside the motion (used when the protocol presents videos)
};

struct DisplayOptions {
  bool windowed = false;  // a window of width × height instead of full screen
  int width = 1280, height = 720;
  int display = 0;  // which monitor (SDL display index)
};

// A scripted participant, so tests, CI and `make demo` run whole sessions unattended.
struct SimulationOptions {
  bool enabled = false;
  std::uint64_t seed = 1;
  bool fast = false;    // no waiting: every frame is drawn once, as fast as the machine can
  int stop_after = -1;  // end the session (as Escape + Y would) after this many ratings
};

struct StudySetup {
  SessionProtocol protocol;
  std::string protocol_path, protocol_text;
  std::vector<StudyStimulus> stimuli;
  std::string stimuli_dir;
  CameraOptions camera;
  RenderStyle style;  // its width/height are the video's; on screen sizes scale with the window
  std::string datadir, participant;
  bool resume = false;  // continue the participant's unfinished session (--resume)
  bool new_session =
      false;  // start a new session even though one is unfinished or complete (--new-session)
  // Without either, an unfinished or completed session is asked about on screen, or, for a
  // simulated participant, refused with natlab::Error before the window opens.
  DisplayOptions display;
  SimulationOptions simulate;
  std::string screenshots_dir;  // when set: a PNG of the first frame of each kind of screen
};

struct TimingSummary {
  bool vsync = false;
  double refresh_hz = 0;       // what the display reports (0: unknown)
  double frame_period_ms = 0;  // the period presentation was paced to
  long stimulus_flips = 0;
  long dropped = 0;  // intervals over 1.5 frame periods while stimuli played
  double max_interval_ms = 0;
  double median_render_ms = 0;  // draw + swap of one stimulus frame
  double p99_render_ms = 0;
};

struct StudyResult {
  int session = 0;
  bool resumed = false;
  int rated_now = 0;    // ratings written by this run
  int rated_total = 0;  // ratings of this session on disk
  int trials = 0;       // trials in the session's schedule
  std::string status;   // complete, aborted, write-error, not-started (answered N on screen)
  std::string message;  // for write-error: what failed; for a signal: which
  std::vector<std::string> warnings;  // e.g. rows of the ratings table that are not whole rows
  std::string ratings_path;
  TimingSummary timing;
};

// Opens the window, runs (or resumes) the session and closes it. Throws natlab::Error for
// setup problems (no display, bad data folder); a write error during the session ends it
// with status "write-error" after telling the participant on screen.
StudyResult run_study(const StudySetup& setup);

}  // namespace natlab::experiment
