#pragma once
// Retargeting: pick the 21 standard joints out of any rig by a joint map, convert units to
// metres and the up axis to +Y.
#include <array>
#include <string>
#include <vector>

#include "motion/motion.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

struct JointMap {
  std::string name;
  double scale = 1.0;                            // source units to metres
  char up = 'y';                                 // source up axis: 'y' or 'z'
  std::array<std::string, joint::count> source;  // source joint for each standard joint
};

// Built-in maps: "bandai-namco" (Bandai Namco Research Motion Dataset, cm) and
// "cmu" (the CMU BVH conversions that use the thesis's joint names, ASF units).
const std::vector<JointMap>& builtin_joint_maps();
const JointMap& builtin_joint_map(const std::string& name);

// A joint map file (TOML; see docs/joint-maps.md): name, scale, up, and a [joints] table
// naming a source joint for every standard joint.
JointMap load_joint_map(const std::string& path);

// The first built-in map whose joints the skeleton has, or nullptr.
const JointMap* detect_joint_map(const Skeleton& source);

// Throws, listing every missing joint, when `source` lacks a joint the map names.
void check_joint_map(const JointMap& map, const Skeleton& source, const std::string& source_name);

// Standard-skeleton positions (metres, Y up) from a source rig's global positions.
Motion retarget(const Motion& positions, const Skeleton& source, const JointMap& map,
                const std::string& source_name);

}  // namespace natlab
