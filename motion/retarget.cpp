#include "motion/retarget.hpp"

#include "core/error.hpp"
#include "core/toml_section.hpp"

namespace natlab {

const std::vector<JointMap>& builtin_joint_maps() {
  static const std::vector<JointMap> maps = {
      {"bandai-namco", 0.01, 'y', {"Hips",   "UpperLeg_L", "LowerLeg_L", "Foot_L",
                                   "Toes_L", "UpperLeg_R", "LowerLeg_R", "Foot_R",
                                   "Toes_R", "Spine",      "Chest",      "Neck",
                                   "Head",   "Shoulder_L", "UpperArm_L", "LowerArm_L",
                                   "Hand_L", "Shoulder_R", "UpperArm_R", "LowerArm_R",
                                   "Hand_R"}},
      // CMU's ASF/AMC length unit is 1/0.45 inch: 0.0254 / 0.45 metres.
      {"cmu", 0.0254 / 0.45, 'y', {"Hips",         "LeftUpLeg",     "LeftLeg",  "LeftFoot",
                                   "LeftToeBase",  "RightUpLeg",    "RightLeg", "RightFoot",
                                   "RightToeBase", "Spine",         "Spine1",   "Neck1",
                                   "Head",         "LeftShoulder",  "LeftArm",  "LeftForeArm",
                                   "LeftHand",     "RightShoulder", "RightArm", "RightForeArm",
                                   "RightHand"}},
  };
  return maps;
}

const JointMap& builtin_joint_map(const std::string& name) {
  for (const auto& m : builtin_joint_maps())
    if (m.name == name) return m;
  std::string known;
  for (const auto& m : builtin_joint_maps()) known += (known.empty() ? "" : ", ") + m.name;
  throw Error("unknown joint map '" + name + "' (built-in maps: " + known +
              "; or give a .toml map file)");
}

JointMap load_joint_map(const std::string& path) {
  const TomlFile file = TomlFile::read(path, "joint map");
  TomlSection top = file.root();
  JointMap map;
  map.name = path;
  top.string("name", map.name);
  // A metre is at most 1e-6 source units (µm) or at least 1e3 (km): beyond that a typo.
  top.number("scale", map.scale, 1e-6, 1e3);
  std::string up = "y";
  if (top.choice("up", up, {"y", "z"})) map.up = up[0];
  auto joints = top.table("joints");
  const auto& standard = standard_skeleton();
  if (joints) {
    for (const auto& name : standard.names) {
      std::string source;
      if (joints->string(name, source))
        map.source[static_cast<std::size_t>(standard.index_of(name))] = source;
    }
    joints->finish();  // a key that is no standard joint: "did you mean 'LeftUpLeg'?"
  }
  top.finish();
  std::string missing;
  for (const auto& n : standard.names)
    if (map.source[static_cast<std::size_t>(standard.index_of(n))].empty())
      missing += (missing.empty() ? "" : ", ") + n;
  if (!missing.empty()) throw Error(path + ": [joints] lacks standard joints: " + missing);
  return map;
}

const JointMap* detect_joint_map(const Skeleton& source) {
  for (const auto& m : builtin_joint_maps()) {
    bool all = true;
    for (const auto& n : m.source) all = all && source.index_of(n) >= 0;
    if (all) return &m;
  }
  return nullptr;
}

void check_joint_map(const JointMap& map, const Skeleton& source, const std::string& source_name) {
  std::string missing;
  for (std::size_t i = 0; i < map.source.size(); ++i)
    if (source.index_of(map.source[i]) < 0)
      missing += (missing.empty() ? "" : ", ") + map.source[i] + " (for " +
                 standard_skeleton().names[i] + ")";
  if (!missing.empty())
    throw Error(source_name + ": joint map '" + map.name +
                "' names joints the file does not have: " + missing);
}

Motion retarget(const Motion& positions, const Skeleton& source, const JointMap& map,
                const std::string& source_name) {
  check_joint_map(map, source, source_name);
  Motion out(positions.fps, positions.frames, joint::count);
  for (int j = 0; j < joint::count; ++j) {
    int src = source.index_of(map.source[static_cast<std::size_t>(j)]);
    for (int f = 0; f < positions.frames; ++f) {
      Vec3 p = positions.position(f, src) * map.scale;
      if (map.up == 'z') p = {p.x, p.z, -p.y};  // Z-up to Y-up: rotate -90° about X
      out.set(f, j, p);
    }
  }
  return out;
}

}  // namespace natlab
