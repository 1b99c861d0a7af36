#pragma once
// Resampling of joint positions to another frame rate.
//
// The default interpolant is a normalised Lanczos kernel with a = 4 (8 source frames per output
// frame), corrected to be exact on straight lines, and low-pass scaled when the rate goes down.
// Going up in rate its output frames lie half an output frame after k / fps, so that no output
// frame copies a source frame: all are interpolated alike, and odd and even frames move alike.
// Linear interpolation leaves every in-between frame with almost no acceleration (30 → 60 fps:
// the ratio of odd- to even-frame acceleration is about 0.2), which a viewer and a classifier both
// see; Catmull–Rom keeps it near 1 only below ~2 Hz. `linear` and `cubic` keep the source frames
// (t = k / fps), for comparison and to rebuild older datasets.
#include <string>

#include "motion/motion.hpp"

namespace natlab {

enum class Interpolation { lanczos, cubic, linear };

// "lanczos", "cubic" (Catmull–Rom), "linear"; throws natlab::Error naming the choices otherwise.
Interpolation parse_interpolation(const std::string& name);
const char* interpolation_name(Interpolation method);

// Frames at t = k / fps (lanczos going up in rate: (k + ½) / fps) for every k with t within the
// source's time span [0, (n-1)/fps_src].
// Works for any source rate (30, 60, 120 fps, odd rates); a call at the same rate (within 0.01 %,
// as BVH frame times are rounded) copies the frames. Beyond the
// ends the source is extended by point reflection (2 p₀ − p₋ₖ), so the first and last frames keep
// their velocity instead of stopping.
Motion resample(const Motion& motion, double fps, Interpolation method = Interpolation::lanczos);

}  // namespace natlab
