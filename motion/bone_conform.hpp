#pragma once
// Skeleton conformance of a stimulus: every frame's joint positions get the standard character's
// bone lengths. A decoded model sample or a blend of two clips does not keep bone lengths (a
// forearm may shrink to a centimetre); real motion capture does, to a tenth of a millimetre, so a
// viewer or a classifier sees the difference. The root path is kept as it is.
//
//  - "ik" (default): the spine, neck, head, collar bones and hips are rebuilt from the root
//    outwards along their own directions; each arm and leg is solved by two-bone IK so that the
//    wrist and the ankle stay where they were (the elbow and knee in the limb's own bending
//    plane), and the toes keep their direction from the ankle. A target out of reach
//    gets the straight limb pointing at it.
//  - "rescale": every bone rebuilt from the root outwards along its own direction (what dataset
//    retargeting does); hands and feet move by the length errors of the bones above them.
#include <string>

#include <nlohmann/json.hpp>

#include "motion/motion.hpp"
#include "motion/reference_skeleton.hpp"

namespace natlab {

enum class ConformMethod { ik, rescale };

ConformMethod parse_conform_method(const std::string& name);  // "ik" or "rescale"
const char* conform_method_name(ConformMethod method);

struct BoneConformReport {
  double max_bone_error_before = 0;  // largest |length / reference − 1| of any bone in any frame
  double max_bone_error_after = 0;
  double max_end_shift = 0;     // metres: largest move of a wrist or ankle
  int out_of_reach_frames = 0;  // limb-frames whose end could not stay within 1 mm
  nlohmann::json to_json() const;
};

// Needs the 21-joint standard skeleton (natlab::Error otherwise).
Motion conform_bone_lengths(const Motion& motion, const ReferenceSkeleton& reference,
                            ConformMethod method = ConformMethod::ik,
                            BoneConformReport* report = nullptr);

// Largest |length / reference − 1| of any bone in any frame.
double max_bone_length_error(const Motion& motion, const ReferenceSkeleton& reference);

}  // namespace natlab
