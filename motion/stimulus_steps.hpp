#pragma once
// What a stimulus's motion goes through after it is decoded and before participants see it, the
// same for every category so the pipeline gives no category away:
//
//  1. conform: the standard character's bone lengths (motion/bone_conform.hpp), for the
//     categories listed (default all three; the thesis had no such step);
//  2. foot lock (motion/foot_lock.hpp), when enabled;
//  3. floor: the clip shifted vertically so its lowest foot joint, over all frames, is at the
//     floor height (the standard character's toe height when standing), so every stimulus stands
//     on the same floor and no frame goes under it.
//
// Torch- and GL-free: the stimulus check applies the same steps to the real clips of its control.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/bone_conform.hpp"
#include "motion/foot_lock.hpp"
#include "motion/motion.hpp"

namespace natlab {

struct ConformOptions {
  bool enabled = true;
  ConformMethod method = ConformMethod::ik;
  std::vector<std::string> categories = {"Gen", "Orig", "Bln"};
  bool applies_to(const std::string& category) const;
  nlohmann::json to_json() const;
};

struct FloorOptions {
  bool enabled = true;
  double height = 0.0425;  // metres: the standard character's lowest foot joint when standing
  nlohmann::json to_json() const;
};

struct StimulusSteps {
  ConformOptions conform;
  bool foot_lock = false;
  FootLockOptions foot_lock_options;
  FloorOptions floor;

  // The steps exactly as the thesis had them: none.
  static StimulusSteps thesis();
  nlohmann::json to_json() const;
  // From a stimulus-set manifest's header ("steps"; a set written before conform and floor
  // existed has only "foot_lock"). Throws natlab::Error naming the key.
  static StimulusSteps from_manifest(const nlohmann::json& header);
};

struct PreparedMotion {
  Motion motion;
  nlohmann::json report;  // per step that ran: conform, foot_lock, floor
};

// Needs the 21-joint standard skeleton.
PreparedMotion prepare_stimulus_motion(const Motion& decoded, const StimulusSteps& steps,
                                       const std::string& category);

// Lowest height of any foot joint (ankles and toes) over the clip, metres.
double lowest_foot_height(const Motion& motion);

}  // namespace natlab
