#pragma once
// The joint-position representation of SPEC §1 (D = 66 per frame):
//   channels 0..62  joint positions in the body-local frame: floor-plane (XZ) translation of
//                   the root and its facing about Y removed; heights kept (joint-major x,y,z);
//   channel  63, 64 root velocity along local x and z (metres per frame, in the frame-t body frame);
//   channel  65     angular velocity about Y (radians per frame).
// Facing comes from the hips and shoulders (across-body vector × up), Gaussian-smoothed in time.
// decode() integrates the velocities back into a global trajectory and is the exact inverse
// of encode() given the start state that encode() reports.
#include <vector>

#include "motion/motion.hpp"

namespace natlab {

inline constexpr int kRepresentationDims = 3 * 21 + 3;

// Where a motion starts on the floor and which way it faces there; decode() starts from it.
struct RootState {
  double x = 0, z = 0;
  double heading = 0;  // radians about +Y; 0 faces +Z
};

struct EncodedMotion {
  std::vector<float> frames;  // frames × 66
  RootState start;
  int count() const { return static_cast<int>(frames.size() / kRepresentationDims); }
};

struct RepresentationOptions {
  double facing_smoothing_sigma = 10.0;  // frames at 60 fps
};

// `motion` must be on the standard skeleton.
EncodedMotion encode_motion(const Motion& motion, const RepresentationOptions& options = {});
Motion decode_motion(const float* frames, int count, double fps, const RootState& start = {});

// Per-frame facing (radians about +Y) of a standard-skeleton motion, smoothed.
std::vector<double> facing_angles(const Motion& motion, double smoothing_sigma);

}  // namespace natlab
