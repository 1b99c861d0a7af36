#pragma once
// Resampling of joint positions to another frame rate by linear interpolation in time.
#include "motion/motion.hpp"

namespace natlab {

// Frames at t = k / fps for every k with t within the source's time span [0, (n-1)/fps_src].
// Works for any source rate (30, 60, 120 fps, odd rates); a same-rate call copies.
Motion resample(const Motion& motion, double fps);

}  // namespace natlab
