#pragma once
// Measured naturalness cues of a motion (issue 4): what participants in the thesis said gave
// generated motion away, computed on global joint positions (metres, Y up, standard skeleton).
#include <nlohmann/json.hpp>

#include "motion/motion.hpp"

namespace natlab {

struct NaturalnessCues {
  // Foot skating: mean horizontal speed (m/s) of the ankle and toe joints over the frames in
  // which each is in ground contact (within `contact_height` of that joint's lowest height in
  // the clip). Near 0 for planted feet; sliding feet score high.
  double foot_skating = 0;
  double contact_fraction = 0;  // share of (joint, frame) pairs counted as in contact
  // Bone-length drift: coefficient of variation (std / mean) of each bone's length over the
  // clip, averaged over bones (0 for a rigid skeleton), and its largest value.
  double bone_length_cv = 0;
  double bone_length_cv_max = 0;
  // Mean magnitude of the third time derivative of joint positions (m/s³), over all joints.
  double mean_jerk = 0;

  nlohmann::json to_json() const;
};

struct CueOptions {
  double contact_height = 0.03;  // metres above the joint's lowest point
};

NaturalnessCues measure_cues(const Motion& motion, const CueOptions& options = {});

}  // namespace natlab
