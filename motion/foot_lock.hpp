#pragma once
// Foot lock: planted feet held still on global joint positions of the standard skeleton
// (metres, Y up), adding no motion of its own:
//
//  1. contacts: per foot (ankle + toe), a frame is in contact when the toe or the ankle is
//     within `contact_height` of that joint's lowest height in the clip and its (smoothed)
//     horizontal speed is below `contact_speed`; short gaps are filled, short runs dropped;
//  2. root correction (off by default): the slide that the planted feet share is taken out of the
//     whole body (every joint shifted by the accumulated, Gaussian-smoothed mean slide of the
//     planted feet, carried on while no foot is planted). It moves the root path, so it is only
//     for motions whose feet slide together by more than a leg can take up;
//  3. per-foot lock: during a run the contact joint is held, in all three axes, where it is on
//     average over the run, by moving the foot (ankle and toe rigidly) with a two-bone IK of the
//     leg (hip → knee → ankle, bone lengths kept, knee in the plane of the original knee). The
//     correction goes to zero before the run and after it over `blend_frames` along a cubic
//     Hermite curve that starts with the hold's own rate of change, so the foot's velocity stays
//     continuous; where the leg cannot reach the target the foot is let go of smoothly over
//     `blend_frames` rather than the leg being stretched straight.
//
// No learning; frames outside the runs and their ramps are not changed.
#include <array>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/motion.hpp"

namespace natlab {

struct FootLockOptions {
  double contact_height = 0.03;  // metres above the joint's lowest height in the clip
  double contact_speed = 0.5;    // m/s, horizontal, on the smoothed speed
  int speed_smoothing =
      3;  // frames of the moving average over the central-difference speed (1: none)
  int min_gap_frames = 3;      // gaps in contact shorter than this are filled
  int min_contact_frames = 4;  // contact runs shorter than this (after filling) are dropped
  int blend_frames = 10;       // frames over which a foot is caught before and let go after its run
  bool root_correction = false;  // step 2; off: every planted foot is fixed by the leg IK alone
  double root_smoothing =
      3.0;  // frames: sigma of the Gaussian over the root correction's steps (0: none)

  void validate() const;  // throws natlab::FieldError naming the protocol key ([stimuli.foot_lock])

  nlohmann::json to_json() const;
};

// Per foot (0 left, 1 right): whether each frame is in contact, after filling and dropping.
struct FootContacts {
  std::array<std::vector<bool>, 2> contact;
  int frames(int foot) const;  // frames in contact
  int runs(int foot) const;    // contact runs
};

struct FootLockReport {
  std::array<int, 2> contact_frames{0, 0};  // left, right
  std::array<int, 2> contact_runs{0, 0};
  double mean_correction = 0;      // metres: mean displacement over all joints and frames
  double max_correction = 0;       // metres: largest displacement of any joint in any frame
  double root_offset_max = 0;      // metres: largest horizontal root offset of step 2
  double foot_correction_max = 0;  // metres: largest horizontal ankle correction of step 3
  int out_of_reach_frames = 0;     // leg-IK frames whose target was out of reach by more than 1 mm
  int released_frames = 0;         // frames where a foot was let go of because the leg was short

  nlohmann::json to_json() const;
};

struct FootLockResult {
  Motion motion;
  FootLockReport report;
};

// Needs the 21-joint standard skeleton (natlab::Error otherwise); any frame count and rate.
FootContacts detect_foot_contacts(const Motion& motion, const FootLockOptions& options = {});
FootLockResult lock_feet(const Motion& motion, const FootLockOptions& options = {});

}  // namespace natlab
