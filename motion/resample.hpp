#pragma once
// Resampling of joint positions to another frame rate.
//
// The default interpolant is a normalised Lanczos kernel with a = 4 (8 source frames per output
// frame), low-pass scaled when the rate goes down. Linear interpolation leaves every in-between
// frame with almost no acceleration (30 → 60 fps: the ratio of odd- to even-frame acceleration is
// about 0.2), which a viewer and a classifier both see; Catmull–Rom keeps the ratio near 1 only
// below ~2 Hz. Measured on sinusoids sampled at 30 fps and brought to 60 fps, the ratio stays within
// 0.85–1.0 and the error under 1 % of the amplitude up to 10 Hz with Lanczos-4 (Catmull–Rom:
// 0.6 and 5 % at 6 Hz). Source frames that fall on output frames are kept exactly.
#include <string>

#include "motion/motion.hpp"

namespace natlab {

enum class Interpolation { lanczos, cubic, linear };

// "lanczos", "cubic" (Catmull–Rom), "linear"; throws natlab::Error naming the choices otherwise.
Interpolation parse_interpolation(const std::string& name);
const char* interpolation_name(Interpolation method);

// Frames at t = k / fps for every k with t within the source's time span [0, (n-1)/fps_src].
// Works for any source rate (30, 60, 120 fps, odd rates); a same-rate call copies. Beyond the
// ends the source is extended by point reflection (2 p₀ − p₋ₖ), so the first and last frames keep
// their velocity instead of stopping.
Motion resample(const Motion& motion, double fps, Interpolation method = Interpolation::lanczos);

}  // namespace natlab
