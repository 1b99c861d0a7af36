#include "motion/motion_io.hpp"

#include "core/error.hpp"
#include "core/npy.hpp"

namespace natlab {

void save_motion_npy(const std::string& path, const Motion& m) {
  npy::save(path, npy::make_f32({m.frames, m.joints, 3}, m.xyz));
}

Motion load_motion_npy(const std::string& path, double fps, int joints) {
  npy::Array a = npy::load(path);
  if (a.shape.size() != 3 || a.shape[2] != 3 || (joints > 0 && a.shape[1] != joints))
    throw Error(path + ": expected a motion array of frames × " + std::to_string(joints) + " × 3");
  Motion m(fps, static_cast<int>(a.shape[0]), static_cast<int>(a.shape[1]));
  m.xyz = npy::to_f32(a, path);
  return m;
}

}  // namespace natlab
