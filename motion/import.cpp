#include "motion/import.hpp"

#include "core/error.hpp"
#include "motion/bvh.hpp"
#include "motion/kinematics.hpp"

namespace natlab {

Motion import_bvh(const std::string& path, const ImportOptions& options) {
  BvhClip clip = load_bvh(path);
  Skeleton skeleton = clip.skeleton();
  const JointMap* map = options.joint_map ? &*options.joint_map : detect_joint_map(skeleton);
  if (!map)
    throw Error(path + ": no built-in joint map fits this rig (joints like '" +
                skeleton.names.front() +
                "'); write a joint map file and pass it with --joint-map (see docs/joint-maps.md)");
  Motion standard = resample(retarget(forward_kinematics(clip), skeleton, *map, path), options.fps,
                             options.resampling);
  if (options.reference) standard = conform_to_reference(standard, *options.reference);
  return standard;
}

}  // namespace natlab
