#include "experiment/stimulus_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.hpp"
#include "motion/motion_io.hpp"
#include "stimuli/video.hpp"

namespace natlab::experiment {
namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::vector<StudyStimulus> load_stimulus_set(const std::string& dir,
                                             const SetExpectations& expect) {
  const StimulusManifest set = read_stimulus_manifest(dir, expect.protocol_path);
  check_set_matches(set, expect);
  const std::string protocol = expect.protocol_path.empty() ? "the protocol" : expect.protocol_path;
  std::vector<StudyStimulus> out;
  for (const auto& entry : set.stimuli) {
    StudyStimulus s;
    s.id = entry.id;
    s.category = entry.category;
    const std::string file = set.file_path(entry);
    if (!std::filesystem::exists(file))
      throw Error(set.path + ": stimulus '" + s.id + "': missing file " + file);
    s.motion = load_motion_npy(file, set.fps);
    s.video = set.video_path(entry);
    // The motion file itself, not only the manifest, must have the protocol's length.
    if (s.motion.frames != expect.frames)
      throw Error("stimulus '" + s.id + "' (" + file + ") has " + std::to_string(s.motion.frames) +
                  " frame" + (s.motion.frames == 1 ? "" : "s") + ", but " + protocol +
                  " asks for " + std::to_string(expect.frames) + " ([stimuli] frames)");
    out.push_back(std::move(s));
  }
  return out;
}

void check_stimulus_videos(const std::vector<StudyStimulus>& stimuli) {
  std::string missing;
  for (const auto& s : stimuli)
    if (!std::filesystem::exists(s.video)) missing += (missing.empty() ? "" : ", ") + s.video;
  if (!missing.empty())
    throw Error(
        "the protocol presents videos, but these are missing (make them with `natlab render`): " +
        missing);
  const StudyStimulus* first = nullptr;
  VideoInfo first_info;
  for (const auto& s : stimuli) {
    const std::string bad = "stimulus '" + s.id + "': video " + s.video;
    VideoInfo info;
    try {
      info = probe_video(s.video);
      decode_video(s.video, 1);  // the first frame decodes
    } catch (const Error& e) {
      throw Error(bad + " cannot be played: " + e.what() + " (make it again with `natlab render`)");
    }
    if (info.width <= 0 || info.height <= 0) throw Error(bad + " has no picture size");
    if (info.frames != s.motion.frames)
      throw Error(bad + " has " + std::to_string(info.frames) + " frames, but its motion has " +
                  std::to_string(s.motion.frames) + " (make it again with `natlab render`)");
    if (std::abs(info.fps - s.motion.fps) > 0.01)
      throw Error(bad + " is at " + number(info.fps) + " fps, but its motion at " +
                  number(s.motion.fps));
    if (!first) {
      first = &s;
      first_info = info;
    } else if (info.width != first_info.width || info.height != first_info.height) {
      throw Error(bad + " is " + std::to_string(info.width) + "x" + std::to_string(info.height) +
                  ", but " + first->video + " is " + std::to_string(first_info.width) + "x" +
                  std::to_string(first_info.height) + ": the set's videos must be one size");
    }
  }
}

}  // namespace natlab::experiment
