#pragma once
// Per-clip features of a motion for the discriminability check (`natlab stimuli check`,
// docs/stimulus-check.md): numbers a classifier can use to tell one category of stimuli from
// another, each with a name and words that say what a higher or a lower value means, so that a
// result reads as a sentence ("In Gen, the left forearm changes length more than in Orig").
//
// Computed on global joint positions of the 21-joint standard skeleton (metres, Y up, any frame
// rate, at least 8 frames). Families: bone-length variation, the root's path, travel relative to
// facing, foot contact and foot height, speed / acceleration / jerk per body part, spectral shares
// of joint velocity, joint-angle ranges and the odd/even-frame acceleration ratio. Every value is
// finite: a feature that is undefined for a clip (a curvature while the root never moves) is 0.
// No torch, no GL.
#include <string>
#include <vector>

#include "motion/motion.hpp"

namespace natlab {

struct ClipFeatureInfo {
  std::string name;   // snake_case key, e.g. "bone_cv_left_forearm"
  std::string label;  // short words for tables: "left forearm length CV"
  std::string unit;   // "m/s", "deg", "" (a ratio or share)
  // Phrases that complete "In Gen, ___ than in Orig" for a higher and a lower value:
  // "the left forearm changes length more" / "the left forearm changes length less".
  std::string higher, lower;
};

struct ClipFeatures {
  std::vector<double> values;  // in the order of clip_feature_info()
};

// The features, in a fixed order (the same for every motion).
const std::vector<ClipFeatureInfo>& clip_feature_info();

// Throws natlab::Error when the motion is not on the 21-joint standard skeleton or has fewer than
// 8 frames.
ClipFeatures measure_clip_features(const Motion& motion);

// Odd/even-frame acceleration ratio of the given joints: the mean magnitude of the second
// difference x[t+1] - 2 x[t] + x[t-1] over odd t, over that over even t, folded to
// min(r, 1/r): 1 when accelerations do not alternate between odd and even frames; linear
// interpolation of 30 fps motion to 60 fps gives ~0.2 (every other second difference is ~0).
// 1 for a motion without acceleration.
double odd_even_acceleration_ratio(const Motion& motion, const std::vector<int>& joints);

}  // namespace natlab
