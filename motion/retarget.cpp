#include "motion/retarget.hpp"

#include <filesystem>
#include <toml++/toml.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "core/error.hpp"

namespace natlab {
namespace {
std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
}  // namespace

const std::vector<JointMap>& builtin_joint_maps() {
  static const std::vector<JointMap> maps = {
      {"bandai-namco", 0.01, 'y',
       {"Hips", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "UpperLeg_R", "LowerLeg_R", "Foot_R", "Toes_R",
        "Spine", "Chest", "Neck", "Head", "Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L", "Shoulder_R",
        "UpperArm_R", "LowerArm_R", "Hand_R"}},
      // CMU's ASF/AMC length unit is 1/0.45 inch: 0.0254 / 0.45 metres.
      {"cmu", 0.0254 / 0.45, 'y',
       {"Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RightUpLeg", "RightLeg", "RightFoot",
        "RightToeBase", "Spine", "Spine1", "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
        "RightShoulder", "RightArm", "RightForeArm", "RightHand"}},
  };
  return maps;
}

const JointMap& builtin_joint_map(const std::string& name) {
  for (const auto& m : builtin_joint_maps())
    if (m.name == name) return m;
  std::string known;
  for (const auto& m : builtin_joint_maps()) known += (known.empty() ? "" : ", ") + m.name;
  throw Error("unknown joint map '" + name + "' (built-in maps: " + known + "; or give a .toml map file)");
}

JointMap load_joint_map(const std::string& path) {
  {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) throw Error("cannot open joint map '" + path + "': no such file");
    if (!std::filesystem::is_regular_file(path, ec)) throw Error("cannot open joint map '" + path + "': not a regular file");
  }
  toml::table doc;
  try {
    doc = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw error_at(path, static_cast<long>(e.source().begin.line), std::string(e.description()));
  }
  auto line_of = [](const toml::node& n) { return static_cast<long>(n.source().begin.line); };
  JointMap map;
  map.name = path;
  const auto& standard = standard_skeleton();
  std::set<std::string> seen;
  for (const auto& [key, node] : doc) {
    std::string k(key.str());
    if (k == "name") {
      if (!node.is_string()) throw error_at(path, line_of(node), "'name' must be a string");
      map.name = *node.value<std::string>();
    } else if (k == "scale") {
      auto v = node.value<double>();
      if (!v || !std::isfinite(*v) || *v <= 0)
        throw error_at(path, line_of(node), "'scale' must be a positive number (source units to metres)");
      // A metre is at most 1e-6 source units (µm) or at least 1e3 (km): beyond that a typo.
      if (*v < 1e-6 || *v > 1e3)
        throw error_at(path, line_of(node), "'scale' " + format_number(*v) + " is out of range (1e-6 to 1000 metres per source unit)");
      map.scale = *v;
    } else if (k == "up") {
      auto v = node.value<std::string>();
      if (!v || (*v != "y" && *v != "z")) throw error_at(path, line_of(node), "'up' must be \"y\" or \"z\"");
      map.up = (*v)[0];
    } else if (k == "joints") {
      const toml::table* joints = node.as_table();
      if (!joints) throw error_at(path, line_of(node), "'joints' must be a table");
      for (const auto& [jkey, jnode] : *joints) {
        std::string name(jkey.str());
        int index = standard.index_of(name);
        if (index < 0)
          throw error_at(path, line_of(jnode), "'" + name + "' is not a standard joint (Hips, LeftUpLeg, … RightHand)");
        auto v = jnode.value<std::string>();
        if (!v) throw error_at(path, line_of(jnode), "joint '" + name + "' must name a source joint as a string");
        map.source[static_cast<std::size_t>(index)] = *v;
        seen.insert(name);
      }
    } else {
      throw error_at(path, line_of(node), "unknown key '" + k + "' (expected name, scale, up, joints)");
    }
  }
  std::string missing;
  for (const auto& n : standard.names)
    if (!seen.count(n)) missing += (missing.empty() ? "" : ", ") + n;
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
      missing += (missing.empty() ? "" : ", ") + map.source[i] + " (for " + standard_skeleton().names[i] + ")";
  if (!missing.empty())
    throw Error(source_name + ": joint map '" + map.name + "' names joints the file does not have: " + missing);
}

Motion retarget(const Motion& positions, const Skeleton& source, const JointMap& map, const std::string& source_name) {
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
