#pragma once
// Measured naturalness cues of a motion (issues 4 and 9): the artefacts that give generated
// motion away to a viewer, computed on global joint positions (metres, Y up, the 21-joint
// standard skeleton, any frame rate). No torch, no GL.
//
// Typical values (240-frame clips at 60 fps): real motion capture scores a planted-foot
// speed of ~0.01 m/s, a high-frequency share of ~0.01, a root jitter of ~0.6 m/s² and no frozen
// frames; a jittery model scores ~0.35 m/s, ~0.5 and ~6 m/s².
#include <vector>

#include <nlohmann/json.hpp>

#include "motion/motion.hpp"

namespace natlab {

struct NaturalnessCues {
  // Foot sliding. For each of LeftFoot, LeftToeBase, RightFoot and RightToeBase, a frame is
  // "planted" when the joint's height is within CueOptions::planted_height of that joint's lowest
  // height in the clip. The cue is the median, over all planted (joint, frame) pairs, of the
  // joint's horizontal (XZ) speed by central difference (frames 1 .. T-2), in m/s. The median
  // ignores the few swing frames that pass near the floor; a planted foot that slides scores its
  // sliding speed. 0 when no frame is planted.
  double planted_foot_speed = 0;
  double planted_fraction =
      0;  // planted (joint, frame) pairs / all pairs with a central difference
  // The same median of the planted joints' vertical speed, m/s: a held foot does not bob.
  double planted_foot_vertical_speed = 0;
  // Jitter: the share of joint-velocity power above CueOptions::high_frequency_hz. Velocities are
  // the frame differences of all 21 joints x 3 axes; per channel the mean is removed, a Hann
  // window applied and the one-sided power spectrum taken (DFT); the power at frequencies above
  // the cut-off, summed over channels, over the total power summed over channels. In [0, 1];
  // 0 for a motion without velocity variation.
  double high_frequency_share = 0;
  // Mean magnitude of the joints' second difference on odd frames over that on even frames: 1
  // for motion captured at the rate it is shown; about 0.2 for 30 fps capture brought to 60 fps
  // by linear interpolation (every in-between frame lies on a straight line).
  double odd_even_acceleration_ratio = 1;
  // RMS of the Hips' 3-D acceleration (second difference x fps²), m/s².
  double root_jitter = 0;
  // Bone-length drift: coefficient of variation (std / mean) of each bone's length over the
  // clip, averaged over bones (0 for a rigid skeleton), and its largest value.
  double bone_length_cv = 0;
  double bone_length_cv_max = 0;
  // Mean magnitude of the third time derivative of joint positions (m/s³), over all joints.
  double mean_jerk = 0;
  // Frozen frames: a step (frame f to f+1) is frozen when every joint moves less than
  // CueOptions::frozen_step. A run of k >= CueOptions::frozen_min_steps consecutive frozen steps
  // covers k + 1 frames, all counted. So a pose held for n identical frames counts n when
  // n - 1 >= 5 (e.g. a frame followed by 10 exact repeats: 11), and 0 when n <= 5. Padding with
  // repeated frames produces such runs; real standing still has sway and noise.
  int frozen_frames = 0;

  // Keys: planted_foot_speed_m_per_s, planted_foot_vertical_speed_m_per_s, planted_fraction,
  // high_frequency_share, odd_even_acceleration_ratio, root_jitter_m_per_s2, bone_length_cv,
  // bone_length_cv_max, mean_jerk_m_per_s3, frozen_frames.
  nlohmann::json to_json() const;
};

struct CueOptions {
  double planted_height = 0.02;    // metres above the joint's lowest point in the clip
  double high_frequency_hz = 8.0;  // cut-off of high_frequency_share
  double frozen_step = 5e-5;       // metres per frame that every joint stays below
  int frozen_min_steps = 5;        // consecutive frozen steps that make a run
};

// Throws natlab::Error when the motion is not on the 21-joint standard skeleton.
NaturalnessCues measure_cues(const Motion& motion, const CueOptions& options = {});

// NaturalnessCues::frozen_frames alone (cheap: no spectrum), for any skeleton.
int count_frozen_frames(const Motion& motion, const CueOptions& options = {});

// The spread of a category: each motion is encoded with encode_motion (motion/representation.hpp)
// and, over all unordered pairs, the mean over frames and joints of the Euclidean distance
// between the body-local joint positions (channels 0..62) is averaged; in millimetres. Pairs of
// different lengths compare their common first frames. NaN for fewer than two motions.
double mean_pairwise_distance_mm(const std::vector<const Motion*>& motions);

}  // namespace natlab
