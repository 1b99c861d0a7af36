#pragma once
// Forward kinematics: BVH channel values to global joint positions, in file units.
#include "motion/bvh.hpp"
#include "motion/motion.hpp"

namespace natlab {

// Local rotation of one joint in one frame: the product of its rotation channels in the
// order the file lists them (BVH's convention, e.g. "Zrotation Xrotation Yrotation" is
// Rz · Rx · Ry).
Mat3 local_rotation(const BvhJoint& joint, const double* frame_values);

// Global positions of every joint (End Sites included), one forward loop over the
// parent-ordered joints. A joint's position channels, when present, replace its OFFSET
// (the convention of the Bandai Namco, CMU and Character Creator exports).
Motion forward_kinematics(const BvhClip& clip);

}  // namespace natlab
