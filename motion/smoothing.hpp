#pragma once
// Gaussian smoothing over time of a per-frame signal, for corrections that must add no power
// above a few hertz: at sigma = 2 frames (60 fps) an 8 Hz component keeps a quarter of its
// amplitude, a 2 Hz one 92 %.
#include <vector>

#include "motion/vec3.hpp"

namespace natlab {

// Each frame the Gaussian-weighted mean of the frames within 3 sigma, the weights renormalised
// at the ends (so a constant stays constant). sigma <= 0 returns the input.
std::vector<Vec3> gaussian_smoothed(const std::vector<Vec3>& signal, double sigma);

}  // namespace natlab
