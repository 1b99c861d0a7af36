#include "experiment/stimulus_list.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "core/error.hpp"
#include "experiment/stimulus_categories.hpp"
#include "experiment/data_log.hpp"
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
  std::string manifest_path = dir + "/manifest.json";
  if (!std::filesystem::exists(manifest_path))
    throw Error(dir +
                ": not a stimulus set (no manifest.json; make one with `natlab stimuli build`)");
  nlohmann::json manifest = read_json(manifest_path);
  if (!manifest.is_object() || manifest.value("format", "") != "natlab-stimulus-set")
    throw Error(manifest_path +
                ": not a natlab stimulus set manifest (format is not 'natlab-stimulus-set')");
  const std::string rebuild =
      " (build the set again with `natlab stimuli build " + expect.protocol_path + "`)";
  const std::string protocol = expect.protocol_path.empty() ? "the protocol" : expect.protocol_path;
  std::vector<StudyStimulus> out;
  std::set<std::string> ids;
  std::map<std::string, int> counts;
  try {
    if (!manifest.contains("version") || !manifest["version"].is_number_integer())
      throw Error(manifest_path +
                  ": the manifest has no version; natlab reads stimulus set version " +
                  std::to_string(kStimulusSetVersion) + rebuild);
    if (int v = manifest["version"].get<int>(); v != kStimulusSetVersion)
      throw Error(manifest_path + ": stimulus set version " + std::to_string(v) +
                  ", but this natlab reads version " + std::to_string(kStimulusSetVersion) +
                  rebuild);
    if (!manifest.contains("fps") || !manifest["fps"].is_number())
      throw Error(manifest_path + ": the manifest does not say the set's frame rate (fps)" +
                  rebuild);
    const double fps = manifest["fps"].get<double>();
    if (std::abs(fps - expect.fps) > 1e-9)
      throw Error(manifest_path + ": the set is at " + number(fps) + " fps, but " + protocol +
                  " asks for " + std::to_string(expect.fps) + " ([stimuli] fps)");
    for (const auto& entry : manifest.at("stimuli")) {
      StudyStimulus s;
      s.id = entry.at("id").get<std::string>();
      s.category = entry.at("category").get<std::string>();
      if (!ids.insert(s.id).second)
        throw Error(manifest_path + ": stimulus id '" + s.id + "' appears twice");
      if (!is_category(s.category))
        throw Error(manifest_path + ": stimulus '" + s.id + "': unknown category '" + s.category +
                    "' (Gen, Orig or Bln)");
      std::string file = dir + "/" + entry.at("file").get<std::string>();
      if (!std::filesystem::exists(file))
        throw Error(manifest_path + ": stimulus '" + s.id + "': missing file " + file);
      s.motion = load_motion_npy(file, fps);
      s.video = std::filesystem::path(file).replace_extension(".mp4").string();
      if (s.motion.frames != expect.frames)
        throw Error("stimulus '" + s.id + "' (" + file + ") has " +
                    std::to_string(s.motion.frames) + " frame" + (s.motion.frames == 1 ? "" : "s") +
                    ", but " + protocol + " asks for " + std::to_string(expect.frames) +
                    " ([stimuli] frames)");
      ++counts[s.category];
      out.push_back(std::move(s));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest_path + ": " + e.what());
  }
  if (out.empty()) throw Error(manifest_path + ": the set has no stimuli");
  bool same = true;
  for (const char* c : kCategories) {
    auto want = expect.counts.find(c);
    auto have = counts.find(c);
    same = same && (want == expect.counts.end() ? 0 : want->second) ==
                       (have == counts.end() ? 0 : have->second);
  }
  if (!same)
    throw Error(dir + ": the set has " + counts_text(counts) + " stimuli, but " + protocol +
                " asks for " + counts_text(expect.counts) +
                " ([stimuli.gen], [stimuli.orig], [stimuli.bln] count); build the set from this "
                "protocol, or run it with the "
                "protocol it was built from");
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
