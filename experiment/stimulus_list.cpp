#include "experiment/stimulus_list.hpp"

#include <filesystem>
#include <set>

#include "core/error.hpp"
#include "experiment/data_log.hpp"
#include "motion/motion_io.hpp"

namespace natlab::experiment {

std::vector<StudyStimulus> load_stimulus_set(const std::string& dir) {
  std::string manifest_path = dir + "/manifest.json";
  if (!std::filesystem::exists(manifest_path))
    throw Error(dir + ": not a stimulus set (no manifest.json; make one with `natlab stimuli build`)");
  nlohmann::json manifest = read_json(manifest_path);
  if (manifest.value("format", "") != "natlab-stimulus-set")
    throw Error(manifest_path + ": not a natlab stimulus set manifest (format is not 'natlab-stimulus-set')");
  std::vector<StudyStimulus> out;
  std::set<std::string> ids;
  try {
    for (const auto& entry : manifest.at("stimuli")) {
      StudyStimulus s;
      s.id = entry.at("id").get<std::string>();
      s.category = entry.at("category").get<std::string>();
      if (!ids.insert(s.id).second) throw Error(manifest_path + ": stimulus id '" + s.id + "' appears twice");
      std::string file = dir + "/" + entry.at("file").get<std::string>();
      if (!std::filesystem::exists(file)) throw Error(manifest_path + ": stimulus '" + s.id + "': missing file " + file);
      s.motion = load_motion_npy(file, entry.value("fps", 60.0));
      s.video = std::filesystem::path(file).replace_extension(".mp4").string();
      if (s.motion.frames < 1) throw Error(file + ": the motion has no frames");
      out.push_back(std::move(s));
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(manifest_path + ": " + e.what());
  }
  if (out.empty()) throw Error(manifest_path + ": the set has no stimuli");
  return out;
}

}  // namespace natlab::experiment
