#pragma once
// The standard character: every take is conformed to one set of bone lengths, as the
// thesis's data came on one standard character, so a take from another rig looks to the model
// like a take of the training data. Joint angles (bone directions) are kept; only lengths and
// the root's translation scale change.
#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "motion/motion.hpp"
#include "motion/skeleton.hpp"

namespace natlab {

struct ReferenceSkeleton {
  std::string name;
  // bone_length[j]: distance from joint j to its parent in metres (0 for the root).
  std::array<double, joint::count> bone_length{};
  // Typical height of the lowest foot joint (toe) when standing, metres: conformed takes are
  // shifted vertically so their feet meet the floor at this height.
  double floor_height = 0;

  double leg_length() const;  // thigh + shin, mean of both sides
  nlohmann::json to_json() const;
  static ReferenceSkeleton from_json(const nlohmann::json& j);  // throws natlab::Error
};

// The default reference: the Bandai Namco Research rig (measured over all 524 takes of
// ../shared/data/bandai-namco; its bone lengths vary by < 1 mm between takes).
const ReferenceSkeleton& standard_reference();

// Median bone lengths (and lowest-foot height) of a standard-skeleton motion.
ReferenceSkeleton measure_reference(const Motion& motion);

struct ConformReport {
  double root_scale = 1;       // reference leg length / the take's
  double floor_shift = 0;      // metres added to every height
  double max_bone_change = 0;  // largest |new − old| bone length, metres
};

// Rebuilds every frame from the root outwards: joint = parent + reference length × the
// take's bone direction. The root trajectory is scaled by the ratio of leg lengths (so
// strides fit the new legs and planted feet stay planted), then the take is shifted
// vertically so its feet meet the reference floor height (5th percentile of the per-frame
// lowest foot joint).
Motion conform_to_reference(const Motion& motion, const ReferenceSkeleton& reference,
                            ConformReport* report = nullptr);

}  // namespace natlab
