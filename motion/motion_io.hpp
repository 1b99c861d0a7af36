#pragma once
// Motion files: global joint positions as a NumPy array (frames × joints × 3, float32,
// metres, Y up). The frame rate goes in the file name's sidecar or the stimulus manifest;
// natlab's motions are always 60 fps.
#include <string>

#include "motion/motion.hpp"

namespace natlab {

void save_motion_npy(const std::string& path, const Motion& motion);
// Throws when the array is not frames × joints × 3 float32 (or `joints` differs, if given), and
// names the first value that is not finite or lies beyond 1e6 m.
Motion load_motion_npy(const std::string& path, double fps = 60.0, int joints = 21);

}  // namespace natlab
