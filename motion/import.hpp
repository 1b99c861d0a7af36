#pragma once
// The whole import path for one take: BVH → forward kinematics → standard skeleton (metres,
// Y up) → 60 fps → the standard character's bone lengths. Resampling comes before conforming, so
// the interpolant cannot change a bone's length.
#include <optional>
#include <string>

#include "motion/motion.hpp"
#include "motion/reference_skeleton.hpp"
#include "motion/resample.hpp"
#include "motion/retarget.hpp"

namespace natlab {

struct ImportOptions {
  std::optional<JointMap> joint_map;  // none: detect a built-in map from the joint names
  double fps = 60.0;
  Interpolation resampling = Interpolation::lanczos;
  // Conform every take to this standard character (bone lengths, floor height); none keeps
  // each performer's own proportions.
  std::optional<ReferenceSkeleton> reference = standard_reference();
};

Motion import_bvh(const std::string& path, const ImportOptions& options = {});

}  // namespace natlab
