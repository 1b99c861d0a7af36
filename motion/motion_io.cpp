#include "motion/motion_io.hpp"

#include <cstdio>

#include "core/error.hpp"
#include "core/npy.hpp"

namespace natlab {

void save_motion_npy(const std::string& path, const Motion& m) {
  npy::save(path, npy::make_f32({m.frames, m.joints, 3}, m.xyz));
}

Motion load_motion_npy(const std::string& path, double fps, int joints) {
  if (!(fps > 0 && fps <= 10000)) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", fps);
    throw Error(path + ": the frame rate must be positive (at most 10000 fps), got " + buf);
  }
  npy::Array a = npy::load(path);
  if (a.shape.size() != 3 || a.shape[2] != 3 || (joints > 0 && a.shape[1] != joints))
    throw Error(path + ": expected a motion array of frames × " + std::to_string(joints) + " × 3");
  if (a.shape[0] < 1 || a.shape[0] > 10'000'000 || a.shape[1] < 1 || a.shape[1] > 10'000)
    throw Error(path + ": a motion array needs at least one frame and one joint");
  Motion m(fps, static_cast<int>(a.shape[0]), static_cast<int>(a.shape[1]));
  m.xyz = npy::to_f32(a, path);
  // Global positions in metres: a NaN would render as a black screen, 1e6 m is off any stage.
  npy::check_finite(m.xyz, a.shape, path + ": motion (frame, joint, axis)", 1e6);
  return m;
}

}  // namespace natlab
