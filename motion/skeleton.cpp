#include "motion/skeleton.hpp"

namespace natlab {

int Skeleton::index_of(const std::string& name) const {
  for (int i = 0; i < size(); ++i)
    if (names[static_cast<std::size_t>(i)] == name) return i;
  return -1;
}

std::vector<std::pair<int, int>> Skeleton::bones() const {
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < size(); ++i)
    if (parents[static_cast<std::size_t>(i)] >= 0)
      out.emplace_back(i, parents[static_cast<std::size_t>(i)]);
  return out;
}

const Skeleton& standard_skeleton() {
  static const Skeleton s{
      {"Hips",     "LeftUpLeg",    "LeftLeg",      "LeftFoot",    "LeftToeBase", "RightUpLeg",
       "RightLeg", "RightFoot",    "RightToeBase", "Spine",       "Spine1",      "Neck1",
       "Head",     "LeftShoulder", "LeftArm",      "LeftForeArm", "LeftHand",    "RightShoulder",
       "RightArm", "RightForeArm", "RightHand"},
      {-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 10, 13, 14, 15, 10, 17, 18, 19}};
  return s;
}

}  // namespace natlab
