#pragma once
// Skeletons (joint names and parents) and the 21-joint standard skeleton of SPEC §1,
// which every dataset, model and stimulus in natlab uses.
#include <string>
#include <vector>

namespace natlab {

struct Skeleton {
  std::vector<std::string> names;
  std::vector<int> parents;  // -1 for the root; a parent always comes before its children

  int size() const { return static_cast<int>(names.size()); }
  int index_of(const std::string& name) const;  // -1 when absent
  // (child, parent) pairs, one per bone.
  std::vector<std::pair<int, int>> bones() const;
};

// The thesis's standard skeleton: 0 Hips (root), 1 LeftUpLeg … 20 RightHand.
const Skeleton& standard_skeleton();

namespace joint {
enum : int {
  Hips,
  LeftUpLeg,
  LeftLeg,
  LeftFoot,
  LeftToeBase,
  RightUpLeg,
  RightLeg,
  RightFoot,
  RightToeBase,
  Spine,
  Spine1,
  Neck1,
  Head,
  LeftShoulder,
  LeftArm,
  LeftForeArm,
  LeftHand,
  RightShoulder,
  RightArm,
  RightForeArm,
  RightHand,
  count
};
}  // namespace joint

}  // namespace natlab
